//! `ground`: the ground segment's command-line tool. See `ground --help`.

fn main() -> std::process::ExitCode {
    ground_harness::cli::main()
}
