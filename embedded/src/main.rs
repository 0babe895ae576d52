//! The embedded run: on `thumbv7em-none-eabihf` a bare-metal program for QEMU's
//! `netduinoplus2` that reports over semihosting and exits with a status; on the host the
//! same run printing to stdout, the reference `.ci/embedded.sh` compares it with.
#![cfg_attr(target_os = "none", no_std, no_main)]

mod run;

#[cfg(target_os = "none")]
mod board;

#[cfg(not(target_os = "none"))]
fn main() -> std::process::ExitCode {
    use std::io::Write;
    /// Adapts stdout to `core::fmt::Write`.
    struct Stdout;
    impl core::fmt::Write for Stdout {
        fn write_str(&mut self, s: &str) -> core::fmt::Result {
            std::io::stdout()
                .write_all(s.as_bytes())
                .map_err(|_| core::fmt::Error)
        }
    }
    let mut storage = Box::new(run::Storage::new());
    match run::run(&mut storage, &mut Stdout) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            println!("error: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}
