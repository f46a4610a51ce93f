//! The importer's logger and the log categories that `fmi2SetDebugLogging` switches.
//!
//! Every category has a flag. At `fmi2Instantiate` the status categories (warning, discard,
//! error, fatal) are on, so that a refusal is always explained, and the debug categories
//! (`logEvents`, `logCalls`) follow `loggingOn`. `fmi2SetDebugLogging(on, 0, NULL)` sets every
//! flag to `on`; with categories it sets the named ones (`logAll` names them all), as the
//! Reference FMUs do. A message is passed to the logger when its category's flag is on.

use crate::description::LOG_CATEGORIES;
use std::ffi::{c_char, c_int, c_void, CString};

/// fmi2CallbackLogger: variadic C; called with the format `"%s"` and one message.
pub type LoggerCallback = unsafe extern "C" fn(
    component_environment: *mut c_void,
    instance_name: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
    ...
);

/// fmi3LogMessageCallback: not variadic in FMI 3.0; the message is complete text.
pub type LogMessageCallback = unsafe extern "C" fn(
    instance_environment: *mut c_void,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
);

/// The importer's logging function: FMI 2.0's variadic one (called with `"%s"`) or FMI 3.0's.
#[derive(Clone, Copy)]
enum Sink {
    Fmi2(LoggerCallback),
    Fmi3(LogMessageCallback),
}

/// The status codes of fmi2Status.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    Ok = 0,
    Warning = 1,
    Discard = 2,
    Error = 3,
    Fatal = 4,
    Pending = 5,
}

/// A log category (index into [`LOG_CATEGORIES`]; `logAll` is not a category of its own).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Category {
    Events = 0,
    Calls = 1,
    Warning = 2,
    Discard = 3,
    Error = 4,
    Fatal = 5,
}

/// Number of switchable categories (`logAll` excluded).
const CATEGORY_COUNT: usize = LOG_CATEGORIES.len() - 1;

impl Category {
    fn name(self) -> &'static str {
        LOG_CATEGORIES[self as usize].0
    }

    /// The category of a message of a call that returns `status`.
    pub fn of_status(status: Status) -> Category {
        match status {
            Status::Ok | Status::Pending => Category::Events,
            Status::Warning => Category::Warning,
            Status::Discard => Category::Discard,
            Status::Error => Category::Error,
            Status::Fatal => Category::Fatal,
        }
    }
}

/// The logger of one instance.
pub struct Logger {
    callback: Option<Sink>,
    environment: *mut c_void,
    instance_name: CString,
    enabled: [bool; CATEGORY_COUNT],
}

impl Logger {
    pub fn new(
        callback: Option<LoggerCallback>,
        environment: *mut c_void,
        instance_name: &str,
        logging_on: bool,
    ) -> Logger {
        Self::with_sink(
            callback.map(Sink::Fmi2),
            environment,
            instance_name,
            logging_on,
        )
    }

    /// The logger of an FMI 3.0 instance (`fmi3LogMessageCallback`, its instance environment).
    pub fn new_fmi3(
        callback: Option<LogMessageCallback>,
        environment: *mut c_void,
        instance_name: &str,
        logging_on: bool,
    ) -> Logger {
        Self::with_sink(
            callback.map(Sink::Fmi3),
            environment,
            instance_name,
            logging_on,
        )
    }

    fn with_sink(
        callback: Option<Sink>,
        environment: *mut c_void,
        instance_name: &str,
        logging_on: bool,
    ) -> Logger {
        let mut enabled = [true; CATEGORY_COUNT];
        enabled[Category::Events as usize] = logging_on;
        enabled[Category::Calls as usize] = logging_on;
        Logger {
            callback,
            environment,
            instance_name: c_string(instance_name),
            enabled,
        }
    }

    pub fn enabled(&self, category: Category) -> bool {
        self.callback.is_some() && self.enabled[category as usize]
    }

    /// Passes one message to the importer if its category is on.
    pub fn log(&self, status: Status, category: Category, message: &str) {
        if !self.enabled(category) {
            return;
        }
        let category = c_string(category.name());
        let message = c_string(message);
        // SAFETY: the callback and environment are the importer's, given to fmi2Instantiate
        // or fmi3InstantiateCoSimulation; the strings live until the call returns.
        match self.callback {
            Some(Sink::Fmi2(callback)) => unsafe {
                callback(
                    self.environment,
                    self.instance_name.as_ptr(),
                    status as c_int,
                    category.as_ptr(),
                    c"%s".as_ptr(),
                    message.as_ptr(),
                );
            },
            Some(Sink::Fmi3(callback)) => unsafe {
                callback(
                    self.environment,
                    status as c_int,
                    category.as_ptr(),
                    message.as_ptr(),
                );
            },
            None => {}
        }
    }

    /// `fmi2SetDebugLogging`; an unknown category is refused (nothing changes then).
    pub fn set_debug_logging(&mut self, on: bool, categories: &[String]) -> Result<(), String> {
        if categories.is_empty() {
            self.enabled = [on; CATEGORY_COUNT];
            return Ok(());
        }
        let mut enabled = self.enabled;
        for name in categories {
            if name == "logAll" {
                enabled = [on; CATEGORY_COUNT];
                continue;
            }
            let index = LOG_CATEGORIES[..CATEGORY_COUNT]
                .iter()
                .position(|(c, _)| c == name)
                .ok_or_else(|| {
                    let known: Vec<&str> = LOG_CATEGORIES.iter().map(|(c, _)| *c).collect();
                    format!(
                        "unknown log category `{name}` (known: {})",
                        known.join(", ")
                    )
                })?;
            enabled[index] = on;
        }
        self.enabled = enabled;
        Ok(())
    }
}

/// Refuses a name that is no declared log category (`logAll` included).
pub fn check_category(name: &str) -> Result<(), String> {
    if LOG_CATEGORIES.iter().any(|(c, _)| *c == name) {
        Ok(())
    } else {
        let known: Vec<&str> = LOG_CATEGORIES.iter().map(|(c, _)| *c).collect();
        Err(format!(
            "unknown log category `{name}` (known: {})",
            known.join(", ")
        ))
    }
}

/// A C string of `text`, with any NUL replaced (a message is never lost to a stray NUL).
pub fn c_string(text: &str) -> CString {
    CString::new(text.replace('\0', "\u{fffd}")).expect("NULs were replaced")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn categories_switch_by_name() {
        let mut l = Logger::new(None, std::ptr::null_mut(), "x", false);
        // no callback: nothing is enabled
        assert!(!l.enabled(Category::Error));
        assert!(l.set_debug_logging(true, &["logCalls".into()]).is_ok());
        assert!(l.enabled[Category::Calls as usize]);
        assert!(!l.enabled[Category::Events as usize]);
        assert!(l.set_debug_logging(true, &["nope".into()]).is_err());
        assert!(l.set_debug_logging(false, &["logAll".into()]).is_ok());
        assert!(!l.enabled.iter().any(|&e| e));
    }
}
