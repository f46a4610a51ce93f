//! A throw-away PostgreSQL cluster of the tests' own: `initdb` and `postgres` on a free
//! loopback port, under `target/pg-tests/`, run as a non-root user when the tests run as root
//! (PostgreSQL refuses root): `postgres` if that user exists, else `nobody`, owning the
//! cluster's directory.
//!
//! The server binary runs on SQLite unless `AGRIVIB_TEST_STORE=postgres`; then every
//! [`super::Server`] gets `--database` for a database of the shared cluster named after its
//! data directory (a restart on the same directory finds its jobs again). The cluster is
//! started once per test binary, from a thread that lives as long as the binary, and its
//! postgres process is killed when the binary exits (`PR_SET_PDEATHSIG`), so no test leaves
//! one behind. `initdb` is found on `PATH`, in `$AGRIVIB_PG_BIN`, or in
//! `/usr/lib/postgresql/*/bin` (Debian); none there is a failure saying what to install.

use std::net::TcpListener;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{mpsc, Mutex, OnceLock};
use std::time::{Duration, Instant};

/// The store the server tests run on: `AGRIVIB_TEST_STORE` = `sqlite` (default) or `postgres`.
pub fn testing_postgres() -> bool {
    match std::env::var("AGRIVIB_TEST_STORE").as_deref() {
        Ok("postgres") => true,
        Ok("sqlite") | Err(_) => false,
        Ok(other) => panic!("AGRIVIB_TEST_STORE={other}: expected sqlite or postgres"),
    }
}

/// The lease of the servers the suites start on PostgreSQL, s: short, so that a restart
/// after a kill -9 does not wait the default 30 s, long enough for a loaded machine.
pub const TEST_LEASE_S: u64 = 5;
/// How long the cluster may take to accept connections.
const READY_TIMEOUT: Duration = Duration::from_secs(60);
/// The cluster's superuser (no password: `trust` on loopback).
pub const SUPERUSER: &str = "agrivib";

/// The directory holding PostgreSQL's programs.
pub fn bin_dir() -> PathBuf {
    if let Some(dir) = std::env::var_os("AGRIVIB_PG_BIN") {
        return PathBuf::from(dir);
    }
    let on_path = std::env::var_os("PATH")
        .map(|p| std::env::split_paths(&p).collect::<Vec<_>>())
        .unwrap_or_default();
    if let Some(dir) = on_path.into_iter().find(|d| d.join("initdb").exists()) {
        // A link on PATH (`/usr/local/bin/initdb`) to the directory with the rest (psql).
        let initdb = std::fs::canonicalize(dir.join("initdb")).unwrap_or(dir.join("initdb"));
        return initdb.parent().map_or(dir, Path::to_path_buf);
    }
    let mut debian: Vec<PathBuf> = std::fs::read_dir("/usr/lib/postgresql")
        .map(|entries| {
            entries
                .filter_map(|e| e.ok().map(|e| e.path().join("bin")))
                .filter(|bin| bin.join("initdb").exists())
                .collect()
        })
        .unwrap_or_default();
    // The newest major version: "9.6" sorts before "15" by number.
    debian.sort_by_key(|bin| {
        bin.parent()
            .and_then(|v| v.file_name())
            .and_then(|v| v.to_str())
            .and_then(|v| v.split('.').next()?.parse::<u32>().ok())
            .unwrap_or(0)
    });
    debian.pop().unwrap_or_else(|| {
        panic!(
            "PostgreSQL's initdb is not installed (looked on PATH, in $AGRIVIB_PG_BIN and in \
             /usr/lib/postgresql/*/bin): install it (Debian: apt-get install postgresql), or \
             run `cargo xtask test`, which does when it is root"
        )
    })
}

/// The uid and gid that run PostgreSQL: this process's, or an unprivileged user's when root.
fn cluster_user() -> Option<(u32, u32)> {
    // SAFETY: getuid has no preconditions.
    if unsafe { libc::getuid() } != 0 {
        return None;
    }
    for name in [c"postgres", c"nobody"] {
        // SAFETY: a NUL-terminated name; the result is read at once, before another call.
        let entry = unsafe { libc::getpwnam(name.as_ptr()) };
        if !entry.is_null() {
            // SAFETY: not null, so it points at a passwd record.
            let entry = unsafe { &*entry };
            return Some((entry.pw_uid, entry.pw_gid));
        }
    }
    panic!("running as root, and there is neither a `postgres` nor a `nobody` user to run PostgreSQL as");
}

fn as_cluster_user(command: &mut Command) -> &mut Command {
    if let Some((uid, gid)) = cluster_user() {
        command.uid(uid).gid(gid);
    }
    command
}

fn chown(path: &Path) {
    if let Some((uid, gid)) = cluster_user() {
        std::os::unix::fs::chown(path, Some(uid), Some(gid)).unwrap();
    }
}

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../target"))
}

/// Removes the cluster directories of test binaries that are no longer running.
fn remove_stale_clusters(parent: &Path) {
    for entry in std::fs::read_dir(parent).into_iter().flatten().flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let pid = name.rsplit('-').nth(1).and_then(|p| p.parse::<u32>().ok());
        if pid.is_some_and(|pid| !Path::new(&format!("/proc/{pid}")).exists()) {
            std::fs::remove_dir_all(entry.path()).ok();
        }
    }
}

/// A PostgreSQL cluster of the tests' own.
pub struct Cluster {
    pub dir: PathBuf,
    pub port: u16,
    child: Mutex<Option<Child>>,
    /// `-c NAME=VALUE` settings beyond the harness's own.
    settings: Vec<String>,
}

/// A command to spawn, and where to send the child.
type SpawnRequest = (Command, mpsc::Sender<Child>);

/// Starts `postgres` from a thread that never ends, so that the parent-death signal (which
/// follows the thread that forked) comes only when the test binary exits.
fn spawn_postgres(mut command: Command) -> Child {
    static SPAWNER: OnceLock<Mutex<mpsc::Sender<SpawnRequest>>> = OnceLock::new();
    let spawner = SPAWNER.get_or_init(|| {
        let (sender, requests) = mpsc::channel::<SpawnRequest>();
        std::thread::spawn(move || {
            for (mut command, reply) in requests {
                // SAFETY: prctl is async-signal-safe; nothing else runs between fork and exec.
                unsafe {
                    command.pre_exec(|| {
                        libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL);
                        Ok(())
                    });
                }
                reply.send(command.spawn().expect("start postgres")).ok();
            }
        });
        Mutex::new(sender)
    });
    let (reply, child) = mpsc::channel();
    command.stdin(Stdio::null());
    spawner.lock().unwrap().send((command, reply)).unwrap();
    child.recv().unwrap()
}

impl Cluster {
    /// A new cluster (initdb) under `target/pg-tests/NAME-PID-NANOS`, started.
    pub fn start(name: &str) -> Cluster {
        Cluster::start_with(name, &[])
    }

    /// [`Cluster::start`] with these `NAME=VALUE` server settings too (the benchmark's
    /// `shared_preload_libraries=pg_stat_statements`).
    pub fn start_with(name: &str, settings: &[&str]) -> Cluster {
        let bin = bin_dir();
        let parent = target_dir().join("pg-tests");
        std::fs::create_dir_all(&parent).unwrap();
        remove_stale_clusters(&parent);
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap()
            .as_nanos();
        let dir = parent.join(format!("{name}-{}-{nanos}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        chown(&dir);
        let log = std::fs::File::create(dir.join("initdb.log")).unwrap();
        let status = as_cluster_user(&mut Command::new(bin.join("initdb")))
            .arg("-D")
            .arg(dir.join("data"))
            .args(["-A", "trust", "-U", SUPERUSER, "--no-sync", "-E", "UTF8"])
            .stdout(log.try_clone().unwrap())
            .stderr(log)
            .status()
            .expect("run initdb");
        assert!(
            status.success(),
            "initdb failed: {}",
            std::fs::read_to_string(dir.join("initdb.log")).unwrap_or_default()
        );
        let cluster = Cluster {
            dir,
            port: free_port(),
            child: Mutex::new(None),
            settings: settings.iter().map(|s| s.to_string()).collect(),
        };
        cluster.start_server();
        cluster
    }

    /// Starts (or starts again) the `postgres` server and waits until it takes connections.
    pub fn start_server(&self) {
        let log = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(self.dir.join("postgres.log"))
            .unwrap();
        chown(&self.dir.join("postgres.log"));
        let mut command = Command::new(bin_dir().join("postgres"));
        as_cluster_user(&mut command)
            .arg("-D")
            .arg(self.dir.join("data"))
            .args(["-p", &self.port.to_string(), "-k"])
            .arg(&self.dir)
            .args([
                "-c",
                "listen_addresses=127.0.0.1",
                // Throw-away: durability is not what these tests look at.
                "-c",
                "fsync=off",
                "-c",
                "full_page_writes=off",
                "-c",
                "max_connections=300",
            ])
            .args(self.settings.iter().flat_map(|s| ["-c", s.as_str()]))
            .stdout(log.try_clone().unwrap())
            .stderr(log);
        *self.child.lock().unwrap() = Some(spawn_postgres(command));
        self.wait_ready();
    }

    fn wait_ready(&self) {
        let deadline = Instant::now() + READY_TIMEOUT;
        loop {
            let error = match self.psql("SELECT 1") {
                Ok(_) => return,
                Err(e) => e,
            };
            assert!(
                Instant::now() < deadline,
                "postgres did not take connections within {READY_TIMEOUT:?} ({error}): {}",
                std::fs::read_to_string(self.dir.join("postgres.log")).unwrap_or_default()
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// Stops the server (a fast shutdown: SIGINT), waiting for it to exit.
    pub fn stop_server(&self) {
        if let Some(mut child) = self.child.lock().unwrap().take() {
            // SAFETY: a signal to our own child's pid.
            unsafe { libc::kill(child.id() as i32, libc::SIGINT) };
            child.wait().ok();
        }
    }

    /// Runs one SQL command with `psql` as the superuser on database `postgres`; its output.
    pub fn psql(&self, sql: &str) -> Result<String, String> {
        self.psql_on("postgres", sql)
    }

    pub fn psql_on(&self, database: &str, sql: &str) -> Result<String, String> {
        let out = Command::new(bin_dir().join("psql"))
            .args([
                "-h",
                "127.0.0.1",
                "-p",
                &self.port.to_string(),
                "-U",
                SUPERUSER,
            ])
            .args([
                "-d",
                database,
                "-X",
                "-q",
                "-A",
                "-t",
                "-v",
                "ON_ERROR_STOP=1",
                "-c",
                sql,
            ])
            .stdin(Stdio::null())
            .output()
            .map_err(|e| e.to_string())?;
        if out.status.success() {
            Ok(String::from_utf8_lossy(&out.stdout).trim().to_string())
        } else {
            Err(String::from_utf8_lossy(&out.stderr).into_owned())
        }
    }

    /// A database of this name (made if missing); its URL.
    pub fn database(&self, name: &str) -> String {
        let exists = self
            .psql(&format!(
                "SELECT 1 FROM pg_database WHERE datname = '{name}'"
            ))
            .unwrap();
        if exists != "1" {
            self.psql(&format!("CREATE DATABASE {name}")).unwrap();
        }
        self.url(name)
    }

    pub fn url(&self, database: &str) -> String {
        format!("postgres://{SUPERUSER}@127.0.0.1:{}/{database}", self.port)
    }

    pub fn log(&self) -> String {
        std::fs::read_to_string(self.dir.join("postgres.log")).unwrap_or_default()
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        self.stop_server();
        std::fs::remove_dir_all(&self.dir).ok();
    }
}

/// The cluster this test binary shares between its servers (started on first use).
pub fn shared() -> &'static Cluster {
    static SHARED: OnceLock<Cluster> = OnceLock::new();
    SHARED.get_or_init(|| Cluster::start("shared"))
}

/// The URL of the shared cluster's database for a server on `data_dir`: one database per
/// directory, the same on a restart.
pub fn database_for(data_dir: &Path) -> String {
    use std::hash::{Hash, Hasher};
    let mut hasher = std::collections::hash_map::DefaultHasher::new();
    data_dir.hash(&mut hasher);
    shared().database(&format!("t{:016x}", hasher.finish()))
}
