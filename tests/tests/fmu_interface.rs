//! The packaged FMU's archive, exported symbols and instantiation, through its binary as an
//! importer loads it.

mod fmu_support;

use agrivib_model::state_space::{INPUT_COUNT, OUTPUT_COUNT};
use agrivib_tests::fmi::{self, Callbacks, ERROR};
use fmu_support::*;
use std::ffi::{c_int, CString};
use std::ptr;

// ---- packaging and symbols -------------------------------------------------------------

#[test]
fn the_archive_has_the_fmi_layout_and_the_committed_model_description() {
    let u = fmi::unpacked();
    for entry in [
        "modelDescription.xml",
        "binaries/linux64/AgriVehicle11Dof.so",
        "documentation/index.html",
    ] {
        assert!(
            u.entries.iter().any(|e| e == entry),
            "{entry} missing: {:?}",
            u.entries
        );
    }
    assert!(u.entries.iter().all(|e| !e.contains('\\')));
    let committed =
        std::fs::read_to_string(fmi::workspace().join("modelDescription/modelDescription.xml"))
            .expect("modelDescription/modelDescription.xml");
    // The packaged copy carries generationDateAndTime (the commit time); the committed one
    // is the same document undated.
    let packaged = match u.model_description.find(" generationDateAndTime=\"") {
        Some(at) => {
            let end = at + 24 + u.model_description[at + 24..].find('"').unwrap() + 1;
            format!(
                "{}{}",
                &u.model_description[..at],
                &u.model_description[end..]
            )
        }
        None => u.model_description.clone(),
    };
    assert_eq!(
        packaged, committed,
        "the packaged modelDescription.xml is not the committed one: run `cargo xtask fmu`"
    );
    for v in &md().variables {
        assert!(
            u.documentation
                .contains(&format!("<code>{}</code>", v.name)),
            "documentation lacks {}",
            v.name
        );
        assert!(
            v.description.as_deref().is_some_and(|d| !d.is_empty()),
            "{}",
            v.name
        );
    }
    assert_eq!(md().vrs_of("input").len(), INPUT_COUNT);
    assert_eq!(md().vrs_of("output").len(), OUTPUT_COUNT);
    // The two tone frequencies, the 11 natural frequencies and the 6 static tyre loads.
    assert_eq!(md().names_of("calculatedParameter").len(), 2 + 11 + 6);
}

#[test]
fn exports_the_34_functions_and_nothing_else() {
    let mut expected: Vec<String> = fmi::SYMBOLS.iter().map(|s| s.to_string()).collect();
    expected.sort();
    assert_eq!(expected.len(), 34);
    assert_eq!(fmi::exported_symbols(&fmi::unpacked().library), expected);
    // and they resolve (Library::load resolves every one)
    let f = lib().f;
    unsafe {
        assert_eq!(
            std::ffi::CStr::from_ptr((f.get_version)())
                .to_str()
                .unwrap(),
            "2.0"
        );
        assert_eq!(
            std::ffi::CStr::from_ptr((f.get_types_platform)())
                .to_str()
                .unwrap(),
            "default"
        );
    }
}

// ---- instantiation ---------------------------------------------------------------------

fn try_instantiate(
    callbacks: Option<&Callbacks>,
    name: Option<&str>,
    kind: c_int,
    guid: Option<&str>,
    uri: Option<&str>,
) -> fmi::Component {
    let name = name.map(|n| CString::new(n).unwrap());
    let guid = guid.map(|g| CString::new(g).unwrap());
    let uri = uri.map(|u| CString::new(u).unwrap());
    let p = |s: &Option<CString>| s.as_ref().map_or(ptr::null(), |s| s.as_ptr());
    unsafe {
        (lib().f.instantiate)(
            p(&name),
            kind,
            p(&guid),
            p(&uri),
            callbacks.map_or(ptr::null(), |c| &*c.functions),
            0,
            0,
        )
    }
}

#[test]
fn instantiate_refuses_bad_arguments_with_a_message() {
    let guid = md().guid.as_str();
    let uri = fmi::resource_uri(&fmi::unpacked().dir.0);
    let cases: [(Option<&str>, c_int, Option<&str>, &str); 5] = [
        (
            Some("x"),
            fmi::CO_SIMULATION,
            Some("{00000000-0000-0000-0000-000000000000}"),
            "GUID",
        ),
        (Some("x"), fmi::CO_SIMULATION, None, "GUID"),
        (Some(""), fmi::CO_SIMULATION, Some(guid), "instanceName"),
        (None, fmi::CO_SIMULATION, Some(guid), "instanceName"),
        (Some("x"), fmi::MODEL_EXCHANGE, Some(guid), "co-simulation"),
    ];
    for (name, kind, g, expected) in cases {
        let cb = Callbacks::new(true);
        let c = try_instantiate(Some(&cb), name, kind, g, Some(&uri));
        assert!(c.is_null(), "{name:?} {kind} {g:?} was accepted");
        assert!(
            cb.logged(&[expected]),
            "no message about {expected}: {:?}",
            cb.messages()
        );
    }
    // no callbacks at all: refused, no crash
    assert!(try_instantiate(None, Some("x"), fmi::CO_SIMULATION, Some(guid), Some(&uri)).is_null());
    // no logger: works, silently
    let cb = Callbacks::new(false);
    let c = try_instantiate(
        Some(&cb),
        Some("x"),
        fmi::CO_SIMULATION,
        Some(guid),
        Some(&uri),
    );
    assert!(!c.is_null());
    unsafe {
        assert_eq!((lib().f.do_step)(c, 0.0, 0.1, 0), ERROR); // illegal, logged nowhere
        (lib().f.free_instance)(c);
    }
}

#[test]
fn resource_locations_in_every_form_importers_send() {
    let guid = md().guid.as_str();
    let dir = fmi::unpacked().dir.0.display().to_string();
    let good = [
        format!("file://{dir}/resources"),
        format!("file://{dir}/resources/"),
        format!("file:{dir}/resources"),
        format!("file://localhost{dir}/resources/"),
        format!("file://{}/resources", dir.replace('-', "%2D")),
        "file:///nonexistent/folder%20with%20space/".to_string(),
        String::new(),
    ];
    for uri in &good {
        let cb = Callbacks::new(true);
        let c = try_instantiate(
            Some(&cb),
            Some("x"),
            fmi::CO_SIMULATION,
            Some(guid),
            Some(uri),
        );
        assert!(!c.is_null(), "{uri} refused: {:?}", cb.messages());
        unsafe { (lib().f.free_instance)(c) };
    }
    let cb = Callbacks::new(true);
    let c = try_instantiate(Some(&cb), Some("x"), fmi::CO_SIMULATION, Some(guid), None);
    assert!(!c.is_null(), "NULL resource location refused");
    unsafe { (lib().f.free_instance)(c) };
    for uri in [
        "http://example.org/resources",
        "file://elsewhere/tmp/resources",
        "file:///tmp/%zz",
        "file:relative/resources",
        "resources",
    ] {
        let cb = Callbacks::new(true);
        let c = try_instantiate(
            Some(&cb),
            Some("x"),
            fmi::CO_SIMULATION,
            Some(guid),
            Some(uri),
        );
        assert!(c.is_null(), "{uri} accepted");
        assert!(
            cb.logged(&["fmuResourceLocation"]),
            "{uri}: {:?}",
            cb.messages()
        );
    }
}
