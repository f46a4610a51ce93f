//! Start-up integrity: the store is looked at before it is served, and anything wrong stops
//! the start with what is wrong and how to recover. SQLite itself would open a 0-byte file
//! as a new, empty database and silently drop a WAL whose checksums fail, so both would start
//! an empty server over data that was there; those are checked here, on the bytes, before
//! SQLite opens the file. Then the tables are checked to be ours and `PRAGMA quick_check`
//! runs over every page.

use rusqlite::Connection;
use std::io::Read;
use std::path::{Path, PathBuf};

/// The first 16 bytes of every SQLite 3 database.
const SQLITE_MAGIC: &[u8; 16] = b"SQLite format 3\0";
/// A WAL header's magic, less its last bit (which says the checksums' byte order).
const WAL_MAGIC: u32 = 0x377f_0682;
const WAL_VERSION: u32 = 3_007_000;
const WAL_HEADER_BYTES: usize = 32;
const WAL_FRAME_HEADER_BYTES: usize = 24;
/// The table every agrivib store has had since the first version.
const JOBS_TABLE: &str = "jobs";
/// How many of quick_check's complaints are quoted.
const QUOTED_PROBLEMS: usize = 5;

/// What is wrong with the store on disk; the message says how to recover.
#[derive(Debug, thiserror::Error)]
#[error("{problem}. Nothing was changed. To recover: {recovery}")]
pub struct IntegrityError {
    pub problem: String,
    pub recovery: String,
}

fn move_aside(path: &Path) -> String {
    format!(
        "stop here, keep the file for inspection and move it aside (`mv {p} {p}.damaged`, with \
         its -wal and -shm files if any), then restore a backup into its place or start without \
         one for a new, empty store",
        p = path.display()
    )
}

fn integrity(problem: String, path: &Path) -> IntegrityError {
    IntegrityError {
        problem,
        recovery: move_aside(path),
    }
}

/// The WAL file of a database.
pub fn wal_path(database: &Path) -> PathBuf {
    let mut name = database.as_os_str().to_owned();
    name.push("-wal");
    PathBuf::from(name)
}

/// Checks the files before SQLite sees them: the database is not empty and is an SQLite
/// database, and its WAL (if any) holds no committed transaction that fails its checksum.
/// `Ok(false)`: there is no database (and no WAL), so a new store may be made.
pub fn check_files(database: &Path) -> Result<bool, IntegrityError> {
    let wal = wal_path(database);
    let wal_len = std::fs::metadata(&wal).map(|m| m.len()).unwrap_or(0);
    let length = match std::fs::metadata(database) {
        Ok(m) => m.len(),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            if wal_len > 0 {
                return Err(integrity(
                    format!(
                        "the store's WAL {} ({wal_len} bytes) is there but its database {} is \
                         missing: the WAL holds transactions of a store that was moved or deleted",
                        wal.display(),
                        database.display()
                    ),
                    &wal,
                ));
            }
            return Ok(false);
        }
        Err(e) => {
            return Err(integrity(
                format!("the store {} cannot be read: {e}", database.display()),
                database,
            ))
        }
    };
    if length == 0 {
        return Err(integrity(
            format!(
                "the store {} is an empty (0-byte) file; agrivib never leaves one (a new store \
                 is made aside and moved into place), so its data was lost or truncated",
                database.display()
            ),
            database,
        ));
    }
    let mut head = [0u8; 16];
    let read = std::fs::File::open(database).and_then(|mut f| f.read_exact(&mut head));
    if read.is_err() || &head != SQLITE_MAGIC {
        return Err(integrity(
            format!(
                "{} ({length} bytes) is not an SQLite database (it begins {:?}): another file \
                 is where the store was expected",
                database.display(),
                String::from_utf8_lossy(&head[..length.min(16) as usize])
            ),
            database,
        ));
    }
    if wal_len > 0 {
        let file = std::fs::File::open(&wal).map_err(|e| {
            integrity(
                format!("the store's WAL {} cannot be read: {e}", wal.display()),
                &wal,
            )
        })?;
        check_wal_from(std::io::BufReader::new(file)).map_err(|problem| {
            integrity(
                format!(
                    "the store's WAL {} is damaged: {problem}; SQLite would drop the \
                     transactions in it and start without them",
                    wal.display()
                ),
                database,
            )
        })?;
    }
    Ok(true)
}

/// The WAL checksum (SQLite's `walChecksumBytes`): over pairs of 32-bit words, from `seed`.
fn checksum(bytes: &[u8], big_endian: bool, seed: (u32, u32)) -> (u32, u32) {
    let (mut s0, mut s1) = seed;
    for pair in bytes.chunks_exact(8) {
        let word = |b: &[u8]| {
            let b = [b[0], b[1], b[2], b[3]];
            if big_endian {
                u32::from_be_bytes(b)
            } else {
                u32::from_le_bytes(b)
            }
        };
        s0 = s0.wrapping_add(word(&pair[..4])).wrapping_add(s1);
        s1 = s1.wrapping_add(word(&pair[4..])).wrapping_add(s0);
    }
    (s0, s1)
}

fn be32(bytes: &[u8], at: usize) -> u32 {
    u32::from_be_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]])
}

/// Checks a WAL's bytes: a valid header, and no committed transaction lost behind a frame
/// whose checksum fails. The frames of the current generation (the header's salts) are read
/// in order while their checksum chain holds; a crash may leave a torn or unsynced tail, which
/// holds no commit (a commit is synced with every frame before it), so only a commit frame of
/// this generation after the chain breaks is damage. Frames with other salts are stale ones of
/// an earlier generation, which SQLite ignores by design.
#[cfg(test)]
pub fn check_wal(bytes: &[u8]) -> Result<(), String> {
    check_wal_from(bytes)
}

/// [`check_wal`] over a reader, a frame at a time (a WAL may be as large as the last
/// transaction, and the check holds one frame).
pub fn check_wal_from(mut wal: impl Read) -> Result<(), String> {
    let mut header = [0u8; WAL_HEADER_BYTES];
    let read = read_up_to(&mut wal, &mut header).map_err(|e| format!("reading it: {e}"))?;
    if read < WAL_HEADER_BYTES {
        return Err(format!("{read} bytes, shorter than its 32-byte header"));
    }
    let magic = be32(&header, 0);
    if magic & !1 != WAL_MAGIC {
        return Err(format!("its header's magic number is {magic:#010x}"));
    }
    let big_endian = magic & 1 == 1;
    let version = be32(&header, 4);
    if version != WAL_VERSION {
        return Err(format!("its header's version is {version}"));
    }
    let page_size = be32(&header, 8) as usize;
    if !(512..=65_536).contains(&page_size) || !page_size.is_power_of_two() {
        return Err(format!("its header's page size is {page_size}"));
    }
    let salts = (be32(&header, 16), be32(&header, 20));
    let mut sum = checksum(&header[..24], big_endian, (0, 0));
    if sum != (be32(&header, 24), be32(&header, 28)) {
        return Err("its header fails its checksum".into());
    }
    let mut frame = vec![0u8; WAL_FRAME_HEADER_BYTES + page_size];
    let mut chain_broken_at = None;
    for index in 0.. {
        // A partly written last frame is a torn tail: it ends the WAL.
        let read = read_up_to(&mut wal, &mut frame).map_err(|e| format!("reading it: {e}"))?;
        if read < frame.len() {
            break;
        }
        let frame_salts = (be32(&frame, 8), be32(&frame, 12));
        if frame_salts != salts {
            if chain_broken_at.is_none() {
                chain_broken_at = Some(index);
            }
            continue;
        }
        let commit = be32(&frame, 4) != 0;
        match chain_broken_at {
            None => {
                sum = checksum(&frame[..8], big_endian, sum);
                sum = checksum(&frame[WAL_FRAME_HEADER_BYTES..], big_endian, sum);
                if sum != (be32(&frame, 16), be32(&frame, 20)) {
                    chain_broken_at = Some(index);
                }
            }
            Some(broken) if commit => {
                return Err(format!(
                    "frame {} fails its checksum and a committed transaction follows it (at \
                     frame {})",
                    broken + 1,
                    index + 1
                ));
            }
            Some(_) => {}
        }
    }
    Ok(())
}

/// Fills `buffer` as far as the reader has bytes; returns how many it read.
fn read_up_to(reader: &mut impl Read, buffer: &mut [u8]) -> std::io::Result<usize> {
    let mut filled = 0;
    while filled < buffer.len() {
        match reader.read(&mut buffer[filled..]) {
            Ok(0) => break,
            Ok(n) => filled += n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(filled)
}

/// Checks an open store: its tables are an agrivib store's, and `PRAGMA quick_check` finds
/// every page sound.
pub fn check_database(connection: &Connection, database: &Path) -> Result<(), IntegrityError> {
    let sql = |e: rusqlite::Error| {
        integrity(
            format!(
                "the store {} is damaged: checking it fails ({e})",
                database.display()
            ),
            database,
        )
    };
    let tables: Vec<String> = connection
        .prepare("SELECT name FROM sqlite_schema WHERE type = 'table' ORDER BY name")
        .and_then(|mut s| {
            s.query_map([], |row| row.get(0))?
                .collect::<rusqlite::Result<Vec<String>>>()
        })
        .map_err(sql)?;
    if !tables.is_empty() && !tables.iter().any(|t| t == JOBS_TABLE) {
        return Err(integrity(
            format!(
                "{} is an SQLite database but not an agrivib store (its tables: {}; no `{JOBS_TABLE}`)",
                database.display(),
                tables.join(", ")
            ),
            database,
        ));
    }
    let problems: Vec<String> = connection
        .prepare("PRAGMA quick_check")
        .and_then(|mut s| {
            s.query_map([], |row| row.get(0))?
                .collect::<rusqlite::Result<Vec<String>>>()
        })
        .map_err(sql)?;
    if problems != ["ok"] {
        let quoted: Vec<&str> = problems
            .iter()
            .take(QUOTED_PROBLEMS)
            .map(String::as_str)
            .collect();
        return Err(integrity(
            format!(
                "the store {} is damaged: PRAGMA quick_check reports {} problem(s): {}",
                database.display(),
                problems.len(),
                quoted.join("; ")
            ),
            database,
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A WAL of `frames` frames of a 512-byte page, the last one `commit`ting, checksummed.
    fn wal(frames: usize, commits: &[usize]) -> Vec<u8> {
        let page = 512usize;
        let mut bytes = Vec::new();
        bytes.extend(0x377f_0682u32.to_be_bytes());
        bytes.extend(WAL_VERSION.to_be_bytes());
        bytes.extend((page as u32).to_be_bytes());
        bytes.extend(0u32.to_be_bytes());
        bytes.extend(7u32.to_be_bytes());
        bytes.extend(9u32.to_be_bytes());
        let mut sum = checksum(&bytes, false, (0, 0));
        bytes.extend(sum.0.to_be_bytes());
        bytes.extend(sum.1.to_be_bytes());
        for i in 0..frames {
            let mut header = Vec::new();
            header.extend((i as u32 + 1).to_be_bytes());
            header.extend(u32::from(commits.contains(&i)).to_be_bytes());
            let data = vec![i as u8; page];
            sum = checksum(&header, false, sum);
            sum = checksum(&data, false, sum);
            header.extend(7u32.to_be_bytes());
            header.extend(9u32.to_be_bytes());
            header.extend(sum.0.to_be_bytes());
            header.extend(sum.1.to_be_bytes());
            bytes.extend(header);
            bytes.extend(data);
        }
        bytes
    }

    #[test]
    fn a_sound_wal_and_a_torn_tail_pass() {
        assert_eq!(check_wal(&wal(4, &[1, 3])), Ok(()));
        let mut torn = wal(4, &[1]);
        let last = torn.len() - 10;
        torn[last] ^= 0xff; // the uncommitted tail's last frame
        assert_eq!(check_wal(&torn), Ok(()));
        torn.truncate(torn.len() - 100); // and a partly written frame
        assert_eq!(check_wal(&torn), Ok(()));
    }

    #[test]
    fn a_damaged_header_or_a_lost_commit_is_damage() {
        let mut header = wal(2, &[1]);
        header[2] ^= 1;
        assert!(check_wal(&header).unwrap_err().contains("magic"));
        let mut salt = wal(2, &[1]);
        salt[17] ^= 1;
        assert!(check_wal(&salt).unwrap_err().contains("checksum"));
        let mut frame = wal(4, &[1, 3]);
        frame[WAL_HEADER_BYTES + 24 + 100] ^= 1; // inside frame 1's page
        let problem = check_wal(&frame).unwrap_err();
        assert!(
            problem.contains("frame 1") && problem.contains("frame 2"),
            "{problem}"
        );
        assert!(check_wal(&[1, 2, 3]).is_err());
    }
}
