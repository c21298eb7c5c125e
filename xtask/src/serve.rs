//! A small static file server for `dist/`: GET and HEAD, one thread per connection, no keep-alive.
//!
//! Enough for `cargo xtask serve` and the browser tests, which mount `dist/` under a sub-path to
//! prove the page's URLs are relative. Paths are percent-decoded, then split into segments; `..`
//! is refused and every file is canonicalised and checked to lie inside the root, so neither
//! `../` nor a symlink serves anything outside `dist/`.

use std::fs;
use std::io::{self, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream, ToSocketAddrs};
use std::path::{Path, PathBuf};
use std::thread;
use std::time::Duration;

use anyhow::{Context, Result};

use crate::dist;
use crate::workspace::Workspace;

/// Longest request head accepted (bytes).
const MAX_HEAD: usize = 16 * 1024;
/// A client that sends nothing for this long is dropped.
const READ_TIMEOUT: Duration = Duration::from_secs(10);

/// `cargo xtask serve`: build, then serve `dist/` until interrupted.
///
/// # Errors
/// When the build fails or the port cannot be bound.
pub fn serve_command(ws: &Workspace, port: u16) -> Result<()> {
    dist::dist(ws)?;
    let server = Server::bind(("127.0.0.1", port), &ws.dist_dir(), "/")?.logging(true);
    println!("Serving dist/ at {} (Ctrl-C to stop)", server.url()?);
    server.run();
}

/// A bound server, not yet accepting.
pub struct Server {
    listener: TcpListener,
    root: PathBuf,
    prefix: String,
    log: bool,
}

impl Server {
    /// Binds `addr` to serve `root` under `prefix` (`"/"`, or `"/sub/path/"`).
    ///
    /// # Errors
    /// When `root` does not exist or the address cannot be bound.
    pub fn bind(addr: impl ToSocketAddrs, root: &Path, prefix: &str) -> Result<Self> {
        let root = root.canonicalize().with_context(|| {
            format!("{} does not exist (run `cargo xtask dist`)", root.display())
        })?;
        let listener = TcpListener::bind(addr).context("could not bind the server's port")?;
        let mut prefix = prefix.to_owned();
        if !prefix.starts_with('/') {
            prefix.insert(0, '/');
        }
        if !prefix.ends_with('/') {
            prefix.push('/');
        }
        Ok(Self {
            listener,
            root,
            prefix,
            log: false,
        })
    }

    /// Prints one line per request to stderr.
    #[must_use]
    pub fn logging(mut self, on: bool) -> Self {
        self.log = on;
        self
    }

    /// The address bound (port 0 binds a free one).
    ///
    /// # Errors
    /// When the socket has no local address.
    pub fn local_addr(&self) -> Result<SocketAddr> {
        Ok(self.listener.local_addr()?)
    }

    /// The page's URL, e.g. `http://127.0.0.1:8080/`.
    ///
    /// # Errors
    /// As [`Server::local_addr`].
    pub fn url(&self) -> Result<String> {
        Ok(format!("http://{}{}", self.local_addr()?, self.prefix))
    }

    /// Accepts connections forever.
    pub fn run(self) -> ! {
        loop {
            match self.listener.accept() {
                Ok((stream, _)) => {
                    let root = self.root.clone();
                    let prefix = self.prefix.clone();
                    let log = self.log;
                    thread::spawn(move || {
                        // A client that hangs up early is its own business.
                        let _ = handle(stream, &root, &prefix, log);
                    });
                }
                Err(e) => eprintln!("serve: accept failed: {e}"),
            }
        }
    }

    /// Runs the server on a background thread for the rest of the process.
    pub fn spawn(self) {
        thread::spawn(move || self.run());
    }
}

fn handle(mut stream: TcpStream, root: &Path, prefix: &str, log: bool) -> io::Result<()> {
    stream.set_read_timeout(Some(READ_TIMEOUT))?;
    let mut head = Vec::new();
    let mut buf = [0u8; 2048];
    while !head.windows(4).any(|w| w == b"\r\n\r\n") {
        let n = stream.read(&mut buf)?;
        if n == 0 {
            break;
        }
        head.extend_from_slice(&buf[..n]);
        if head.len() > MAX_HEAD {
            break;
        }
    }
    let response = if head.len() > MAX_HEAD {
        Response::error(431, "Request Header Fields Too Large")
    } else {
        let line = head.split(|&b| b == b'\r').next().unwrap_or_default();
        let line = String::from_utf8_lossy(line);
        let mut parts = line.split(' ');
        match (parts.next(), parts.next(), parts.next()) {
            (Some(method), Some(target), Some(version)) if version.starts_with("HTTP/1.") => {
                let r = respond(method, target, root, prefix);
                if log {
                    eprintln!("{method} {target} -> {}", r.status);
                }
                r
            }
            _ => Response::error(400, "Bad Request"),
        }
    };
    stream.write_all(&response.to_bytes())?;
    stream.flush()
}

/// One response, body included (HEAD's is dropped in [`Response::to_bytes`]).
#[derive(Debug)]
pub struct Response {
    /// Status code.
    pub status: u16,
    reason: &'static str,
    /// Content type.
    pub content_type: &'static str,
    /// Extra header lines, without CRLF.
    extra: Vec<String>,
    /// Body bytes.
    pub body: Vec<u8>,
    head_only: bool,
}

impl Response {
    fn error(status: u16, reason: &'static str) -> Self {
        Self {
            status,
            reason,
            content_type: "text/plain; charset=utf-8",
            extra: Vec::new(),
            body: format!("{status} {reason}\n").into_bytes(),
            head_only: false,
        }
    }

    fn to_bytes(&self) -> Vec<u8> {
        let mut out = format!(
            "HTTP/1.1 {} {}\r\nContent-Type: {}\r\nContent-Length: {}\r\n\
             Cache-Control: no-cache\r\nX-Content-Type-Options: nosniff\r\nConnection: close\r\n",
            self.status,
            self.reason,
            self.content_type,
            self.body.len()
        );
        for line in &self.extra {
            out.push_str(line);
            out.push_str("\r\n");
        }
        out.push_str("\r\n");
        let mut bytes = out.into_bytes();
        if !self.head_only {
            bytes.extend_from_slice(&self.body);
        }
        bytes
    }
}

/// The response to `method target` for files under `root` (canonical) mounted at `prefix`.
#[must_use]
pub fn respond(method: &str, target: &str, root: &Path, prefix: &str) -> Response {
    let head_only = match method {
        "GET" => false,
        "HEAD" => true,
        _ => {
            let mut r = Response::error(405, "Method Not Allowed");
            r.extra.push("Allow: GET, HEAD".to_owned());
            return r;
        }
    };
    let path = target.split(['?', '#']).next().unwrap_or_default();
    let mut response = resolve(path, root, prefix);
    response.head_only = head_only;
    response
}

fn resolve(path: &str, root: &Path, prefix: &str) -> Response {
    // `/sub` for a server mounted at `/sub/`: the page's relative URLs need the slash.
    if format!("{path}/") == prefix {
        return redirect(prefix);
    }
    let Some(rest) = path.strip_prefix(prefix) else {
        return Response::error(404, "Not Found");
    };
    let Some(decoded) = percent_decode(rest) else {
        return Response::error(400, "Bad Request");
    };
    let mut file = root.to_path_buf();
    for segment in decoded.split('/') {
        match segment {
            "" | "." => {}
            ".." => return Response::error(400, "Bad Request"),
            s if s.contains(['\\', '\0']) => return Response::error(400, "Bad Request"),
            s => file.push(s),
        }
    }
    if file.is_dir() {
        if !path.ends_with('/') {
            return redirect(&format!("{path}/"));
        }
        file.push("index.html");
    }
    // Symlinks could still point out of the root: compare the real paths.
    let Ok(real) = file.canonicalize() else {
        return Response::error(404, "Not Found");
    };
    if !real.starts_with(root) || !real.is_file() {
        return Response::error(404, "Not Found");
    }
    match fs::read(&real) {
        Ok(body) => Response {
            status: 200,
            reason: "OK",
            content_type: mime_type(&real),
            extra: Vec::new(),
            body,
            head_only: false,
        },
        Err(_) => Response::error(404, "Not Found"),
    }
}

fn redirect(location: &str) -> Response {
    let mut r = Response::error(301, "Moved Permanently");
    r.extra.push(format!("Location: {location}"));
    r
}

/// Decodes `%XX` escapes; `None` for a broken escape or bytes that are not UTF-8.
fn percent_decode(s: &str) -> Option<String> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = bytes.get(i + 1..i + 3)?;
            let hex = std::str::from_utf8(hex).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

/// Content type by extension. Browsers compile wasm streaming only when it is `application/wasm`,
/// and load ES modules only with a JavaScript type.
#[must_use]
pub fn mime_type(path: &Path) -> &'static str {
    match path.extension().and_then(|e| e.to_str()) {
        Some("html" | "htm") => "text/html; charset=utf-8",
        Some("js" | "mjs") => "text/javascript; charset=utf-8",
        Some("wasm") => "application/wasm",
        Some("css") => "text/css; charset=utf-8",
        Some("svg") => "image/svg+xml",
        Some("png") => "image/png",
        Some("jpg" | "jpeg") => "image/jpeg",
        Some("ico") => "image/x-icon",
        Some("json" | "map") => "application/json",
        Some("txt") => "text/plain; charset=utf-8",
        Some("woff2") => "font/woff2",
        _ => "application/octet-stream",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A throwaway site: index.html, pkg/app_bg.wasm, and a secret beside the root.
    fn site() -> (PathBuf, PathBuf) {
        let base = std::env::temp_dir().join(format!(
            "xtask-serve-{}-{:?}",
            std::process::id(),
            thread::current().id()
        ));
        let root = base.join("dist");
        fs::create_dir_all(root.join("pkg")).unwrap();
        fs::write(root.join("index.html"), "<!doctype html>").unwrap();
        fs::write(root.join("pkg/app_bg.wasm"), b"\0asm").unwrap();
        fs::write(root.join("pkg/my file.js"), "x").unwrap();
        fs::write(base.join("secret.txt"), "no").unwrap();
        (base, root.canonicalize().unwrap())
    }

    #[test]
    fn serves_files_with_types() {
        let (base, root) = site();
        let r = respond("GET", "/", &root, "/");
        assert_eq!(
            (r.status, r.content_type),
            (200, "text/html; charset=utf-8")
        );
        let r = respond("GET", "/pkg/app_bg.wasm?v=1", &root, "/");
        assert_eq!((r.status, r.content_type), (200, "application/wasm"));
        assert_eq!(r.body, b"\0asm");
        assert_eq!(respond("GET", "/pkg/my%20file.js", &root, "/").status, 200);
        assert_eq!(respond("GET", "/nope.js", &root, "/").status, 404);
        fs::remove_dir_all(base).unwrap();
    }

    #[test]
    fn refuses_traversal() {
        let (base, root) = site();
        for target in [
            "/../secret.txt",
            "/pkg/../../secret.txt",
            "/%2e%2e/secret.txt",
            "/pkg/..%2F..%2Fsecret.txt",
            "/..\\secret.txt",
        ] {
            let status = respond("GET", target, &root, "/").status;
            assert!(status == 400 || status == 404, "{target}: {status}");
        }
        assert_eq!(respond("GET", "/%zz", &root, "/").status, 400);
        fs::remove_dir_all(base).unwrap();
    }

    #[test]
    fn mounts_under_a_prefix() {
        let (base, root) = site();
        assert_eq!(respond("GET", "/sub/", &root, "/sub/").status, 200);
        assert_eq!(
            respond("GET", "/sub/pkg/app_bg.wasm", &root, "/sub/").status,
            200
        );
        assert_eq!(
            respond("GET", "/pkg/app_bg.wasm", &root, "/sub/").status,
            404
        );
        let r = respond("GET", "/sub", &root, "/sub/");
        assert_eq!(r.status, 301);
        assert!(r.extra.contains(&"Location: /sub/".to_owned()));
        assert_eq!(respond("GET", "/sub/pkg", &root, "/sub/").status, 301);
        fs::remove_dir_all(base).unwrap();
    }

    #[test]
    fn head_and_other_methods() {
        let (base, root) = site();
        let r = respond("HEAD", "/", &root, "/");
        let bytes = r.to_bytes();
        assert!(String::from_utf8_lossy(&bytes).contains("Content-Length: 15\r\n"));
        assert!(bytes.ends_with(b"\r\n\r\n"));
        assert_eq!(respond("POST", "/", &root, "/").status, 405);
        fs::remove_dir_all(base).unwrap();
    }

    #[test]
    fn answers_over_tcp() {
        let (base, root) = site();
        let server = Server::bind("127.0.0.1:0", &root, "/").unwrap();
        let addr = server.local_addr().unwrap();
        server.spawn();
        let mut s = TcpStream::connect(addr).unwrap();
        s.write_all(b"GET /pkg/app_bg.wasm HTTP/1.1\r\nHost: x\r\n\r\n")
            .unwrap();
        let mut reply = Vec::new();
        s.read_to_end(&mut reply).unwrap();
        let text = String::from_utf8_lossy(&reply);
        assert!(text.starts_with("HTTP/1.1 200 OK\r\n"), "{text}");
        assert!(text.contains("Content-Type: application/wasm\r\n"));
        assert!(reply.ends_with(b"\0asm"));
        fs::remove_dir_all(base).unwrap();
    }
}
