//! `agrivib`: the command line; see [`agrivib::cli`].

fn main() -> std::process::ExitCode {
    agrivib::cli::main()
}
