use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = snell::cli::parse();
    match snell::cli::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(snell::cli::exit_code(&e))
        }
    }
}
