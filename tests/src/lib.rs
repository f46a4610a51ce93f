//! Shared helpers of the integration tests.

/// The struct `Functions` of the C functions the suites call, each resolved by its symbol
/// from a loaded library (`Functions::resolve`), and `SYMBOLS`, every symbol it resolves.
/// The caller's types are those of the standard's FunctionTypes header.
#[macro_export]
macro_rules! c_functions {
    ($( $field:ident : $symbol:literal => fn($($arg:ty),*) $(-> $ret:ty)?; )*) => {
        /// The functions the suites call, resolved by name.
        #[derive(Clone, Copy)]
        pub struct Functions {
            $( pub $field: unsafe extern "C" fn($($arg),*) $(-> $ret)?, )*
        }

        /// Every symbol the harness resolves.
        pub const SYMBOLS: &[&str] = &[$( $symbol, )*];

        impl Functions {
            fn resolve(lib: &libloading::Library) -> Result<Functions, String> {
                // SAFETY: the field types are the standard's function types.
                unsafe {
                    Ok(Functions {
                        $( $field: *lib
                            .get::<unsafe extern "C" fn($($arg),*) $(-> $ret)?>(
                                concat!($symbol, "\0").as_bytes())
                            .map_err(|e| format!("{}: {e}", $symbol))?, )*
                    })
                }
            }
        }
    };
}

pub mod fmi;
pub mod fmi3;
