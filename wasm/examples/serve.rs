//! A tiny static file server for the demo page: serves `wasm/www/` on 127.0.0.1 with the
//! right MIME types (`application/wasm` for the module, so that streaming compilation
//! works).
//!
//! - A directory asked for without its trailing slash (`/demo`) is redirected (301) to
//!   `/demo/`, so that the page's relative asset paths resolve.
//! - When the client accepts gzip and `FILE.gz` exists next to `FILE` and is not older
//!   than it, `FILE.gz` is sent with `Content-Encoding: gzip` (`wasm/build.sh` writes
//!   these with `gzip -9`; a stale one, older than its file, is ignored).
//!
//! ```sh
//! bash wasm/build.sh                                   # builds wasm/www/pkg/
//! cargo run -p td-transfer-wasm --example serve        # http://127.0.0.1:8000/
//! cargo run -p td-transfer-wasm --example serve -- --port 0 --root some/dir
//! ```
//! With `--port 0` the system picks a free port; the first line printed is always
//! `serving <root> at http://127.0.0.1:<port>/`.

use std::io::{BufRead, BufReader, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};

fn mime(path: &Path) -> &'static str {
    match path.extension().and_then(|e| e.to_str()).unwrap_or("") {
        "html" => "text/html; charset=utf-8",
        "js" | "mjs" => "text/javascript; charset=utf-8",
        "css" => "text/css; charset=utf-8",
        "wasm" => "application/wasm",
        "json" => "application/json",
        "svg" => "image/svg+xml",
        "png" => "image/png",
        "ts" | "md" => "text/plain; charset=utf-8",
        "ico" => "image/x-icon",
        _ => "application/octet-stream",
    }
}

fn respond(stream: &mut TcpStream, status: &str, kind: &str, body: &[u8], head: bool) {
    respond_with(stream, status, kind, "", body, head);
}

/// Writes a response; `extra` is further header lines, each ending in `\r\n`.
fn respond_with(
    stream: &mut TcpStream,
    status: &str,
    kind: &str,
    extra: &str,
    body: &[u8],
    head: bool,
) {
    let header = format!(
        "HTTP/1.1 {status}\r\nContent-Type: {kind}\r\nContent-Length: {}\r\n\
         Cache-Control: no-store\r\nVary: Accept-Encoding\r\nConnection: close\r\n{extra}\r\n",
        body.len()
    );
    let _ = stream.write_all(header.as_bytes());
    if !head {
        let _ = stream.write_all(body);
    }
}

fn handle(mut stream: TcpStream, root: &Path) {
    let mut line = String::new();
    let mut reader = BufReader::new(match stream.try_clone() {
        Ok(s) => s,
        Err(_) => return,
    });
    if reader.read_line(&mut line).is_err() {
        return;
    }
    // Read the headers; only Accept-Encoding matters.
    let mut gzip_ok = false;
    let mut h = String::new();
    while reader.read_line(&mut h).is_ok_and(|n| n > 2) {
        if let Some((name, value)) = h.split_once(':')
            && name.trim().eq_ignore_ascii_case("accept-encoding")
        {
            gzip_ok |= value
                .split(',')
                .any(|c| c.split(';').next().is_some_and(|e| e.trim() == "gzip"));
        }
        h.clear();
    }
    let mut parts = line.split_whitespace();
    let method = parts.next().unwrap_or("");
    let target = parts.next().unwrap_or("/");
    if method != "GET" && method != "HEAD" {
        respond(
            &mut stream,
            "405 Method Not Allowed",
            "text/plain",
            b"",
            false,
        );
        return;
    }
    let head = method == "HEAD";
    let path = target.split(['?', '#']).next().unwrap_or("/");
    let mut file = root.to_path_buf();
    for seg in path.split('/').filter(|s| !s.is_empty()) {
        if seg == ".." || seg.contains('\\') {
            respond(
                &mut stream,
                "403 Forbidden",
                "text/plain",
                b"forbidden",
                head,
            );
            return;
        }
        file.push(seg);
    }
    if file.is_dir() {
        if !path.ends_with('/') {
            // Without the slash, the page's relative URLs would resolve one level up.
            let query = &target[path.len()..];
            let extra = format!("Location: {path}/{query}\r\n");
            respond_with(
                &mut stream,
                "301 Moved Permanently",
                "text/plain",
                &extra,
                b"moved",
                head,
            );
            return;
        }
        file.push("index.html");
    }
    if gzip_ok && let Some(body) = fresh_gzip(&file) {
        let extra = "Content-Encoding: gzip\r\n";
        respond_with(&mut stream, "200 OK", mime(&file), extra, &body, head);
        return;
    }
    match std::fs::read(&file) {
        Ok(body) => respond(&mut stream, "200 OK", mime(&file), &body, head),
        Err(_) => respond(
            &mut stream,
            "404 Not Found",
            "text/plain",
            b"not found",
            head,
        ),
    }
}

/// The bytes of `FILE.gz` when it exists and was written no earlier than `FILE`.
fn fresh_gzip(file: &Path) -> Option<Vec<u8>> {
    let mut name = file.as_os_str().to_owned();
    name.push(".gz");
    let gz = PathBuf::from(name);
    let plain_time = std::fs::metadata(file).and_then(|m| m.modified()).ok()?;
    let gz_time = std::fs::metadata(&gz).and_then(|m| m.modified()).ok()?;
    if gz_time < plain_time {
        return None;
    }
    std::fs::read(gz).ok()
}

fn main() {
    let mut port = 8000u16;
    let mut root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("www");
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--port" => port = args.next().and_then(|p| p.parse().ok()).unwrap_or(port),
            "--root" => root = args.next().map(PathBuf::from).unwrap_or(root),
            "--help" | "-h" => {
                println!("serve [--port N] [--root DIR]: static files on 127.0.0.1");
                return;
            }
            other => {
                eprintln!("unknown argument {other:?}; try --help");
                std::process::exit(2);
            }
        }
    }
    if !root.join("pkg").exists() {
        eprintln!(
            "warning: {} has no pkg/; build it first with `bash wasm/build.sh`",
            root.display()
        );
    }
    let listener = match TcpListener::bind(("127.0.0.1", port)) {
        Ok(l) => l,
        Err(e) => {
            eprintln!("cannot listen on 127.0.0.1:{port}: {e}");
            std::process::exit(1);
        }
    };
    let port = listener.local_addr().map(|a| a.port()).unwrap_or(port);
    println!("serving {} at http://127.0.0.1:{port}/", root.display());
    let _ = std::io::stdout().flush();
    for stream in listener.incoming().flatten() {
        let root = root.clone();
        std::thread::spawn(move || handle(stream, &root));
    }
}
