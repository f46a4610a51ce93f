//! Every value reference published before the coupling ports were added keeps its variable:
//! importers store references, so appending may add variables but never move one.
//! `published_references.txt` was written from the modelDescription of commit 954f5cd.

use agrivib_fmu::variables::VariableTable;

#[test]
fn every_published_value_reference_is_unchanged() {
    let table = VariableTable::new();
    let published = include_str!("published_references.txt");
    let mut count = 0;
    for line in published.lines().filter(|l| !l.starts_with('#')) {
        let mut parts = line.split_whitespace();
        let (name, vr, causality) = (
            parts.next().unwrap(),
            parts.next().unwrap().parse::<u32>().unwrap(),
            parts.next().unwrap(),
        );
        let v = table
            .get(vr)
            .unwrap_or_else(|| panic!("value reference {vr} (`{name}`) vanished"));
        assert_eq!(v.name, name, "value reference {vr}");
        assert_eq!(v.causality.name(), causality, "{name}");
        count += 1;
    }
    assert_eq!(count, 148, "the published list itself changed");
    // the coupling ports are new variables after them
    for (name, vr) in [
        ("L_hitch", 1071),
        ("F_cab", 3019),
        ("F_hitch", 3020),
        ("z_cab", 4045),
        ("a_hitch", 4049),
        // validity (issue 16), after the coupling ports
        ("gravity", 1072),
        ("F_static_1", 2013),
        ("F_static_6", 2018),
        ("F_tyre_total_1", 4050),
        ("F_tyre_total_6", 4055),
    ] {
        assert_eq!(table.by_name(name).unwrap().value_reference, vr, "{name}");
    }
}
