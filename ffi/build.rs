//! Gives `libtd_transfer.so` the SONAME `libtd_transfer.so.MAJOR` on ELF targets, so that
//! a host linked against it records the major version it was built for, and an installed
//! `libtd_transfer.so.MAJOR.MINOR.PATCH` with its `libtd_transfer.so.MAJOR` and
//! `libtd_transfer.so` links (`ffi/install.sh`) serves it (issue 17, D10).

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    let os = std::env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    let elf = matches!(
        os.as_str(),
        "linux" | "android" | "freebsd" | "netbsd" | "openbsd" | "dragonfly" | "illumos"
    );
    if elf {
        let major = std::env::var("CARGO_PKG_VERSION_MAJOR").unwrap_or_else(|_| "0".into());
        println!("cargo:rustc-cdylib-link-arg=-Wl,-soname,libtd_transfer.so.{major}");
    }
}
