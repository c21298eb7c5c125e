//! The static file server for `dist/`: tower-http's `ServeDir` on hyper, on one tokio thread.
//!
//! `cargo xtask serve` runs it in the foreground at `/`; the browser tests and the bench run it on a
//! background thread with `dist/` mounted under a sub-path, which proves the page's URLs are
//! relative.
//!
//! `ServeDir` does the file serving: GET and HEAD (405 with `Allow` otherwise), content types from
//! `mime_guess` (`application/wasm` for the wasm, which browsers need to compile it while it
//! downloads), percent-decoding, refusing `..` and any other non-plain path segment, `index.html`
//! for directories with a redirect to the trailing slash, conditional and range requests. What is
//! ours: the mount prefix, a [`Backend`] that refuses files whose real path (symlinks resolved)
//! lies outside the root, `Cache-Control: no-cache` so a rebuilt page is never served stale, and
//! the request log.
//!
//! Why this stack: it replaced a hand-written HTTP/1.1 server. tower-http is what the Rust HTTP
//! ecosystem serves files with, and it does all of the above; axum would only add routing for one
//! mount. tiny_http was the lighter candidate (about 3.5 s of CPU to build, against about 22.5 s
//! for tokio + hyper + tower-http, each alone from an empty target directory on this project's
//! two-core machine), but it serves no files: decoding, traversal checks, types and directories
//! would have stayed home-made. Measured on xtask itself from an empty target directory, three
//! paired runs on that shared machine: 48-73 s (median 59 s) before, 73-109 s (median 86 s) with
//! this stack, about 17 s more CPU. xtask is rarely built from scratch; we took that.

use std::convert::Infallible;
use std::io;
use std::net::{SocketAddr, TcpListener, ToSocketAddrs};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::thread;

use anyhow::{Context, Result};
use http_body_util::Either;
use hyper::body::Incoming;
use hyper::header::{self, HeaderValue};
use hyper::server::conn::http1;
use hyper::service::service_fn;
use hyper::{Request, Response, StatusCode, Uri};
use hyper_util::rt::{TokioIo, TokioTimer};
use tower_http::services::ServeDir;
use tower_http::services::fs::{
    Backend, DefaultServeDirFallback, ServeFileSystemResponseBody, TokioBackend,
};
use tower_service::Service as _;

use crate::dist;
use crate::workspace::Workspace;

/// `cargo xtask serve`: build, then serve `dist/` until interrupted.
///
/// # Errors
/// When the build fails, the port cannot be bound or the server cannot start.
pub fn serve_command(ws: &Workspace, port: u16) -> Result<()> {
    dist::dist(ws, dist::Page::Shipped)?;
    let server = Server::bind(("127.0.0.1", port), &ws.dist_dir(), "/")?.logging(true);
    println!("Serving dist/ at {} (Ctrl-C to stop)", server.url()?);
    server.run()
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

    /// Serves on this thread until the process ends.
    ///
    /// # Errors
    /// Only when the runtime or the listener cannot be set up.
    pub fn run(self) -> Result<()> {
        let runtime = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .context("could not start the server's runtime")?;
        runtime.block_on(self.accept())
    }

    /// Runs the server on a background thread for the rest of the process.
    pub fn spawn(self) {
        thread::spawn(move || {
            if let Err(error) = self.run() {
                eprintln!("serve: {error:#}");
            }
        });
    }

    async fn accept(self) -> Result<()> {
        self.listener.set_nonblocking(true)?;
        let listener = tokio::net::TcpListener::from_std(self.listener)?;
        // `/sub/pkg` redirects to `/sub/pkg/`, not `/pkg/`.
        let redirect_prefix = self.prefix.trim_end_matches('/').to_owned();
        let inside = InsideRoot(Arc::new(self.root.clone()));
        let site = Arc::new(Site {
            files: ServeDir::with_backend(&self.root, inside).redirect_path_prefix(redirect_prefix),
            prefix: self.prefix,
            log: self.log,
        });
        loop {
            let stream = match listener.accept().await {
                Ok((stream, _)) => stream,
                Err(e) => {
                    eprintln!("serve: accept failed: {e}");
                    continue;
                }
            };
            let site = Arc::clone(&site);
            tokio::spawn(async move {
                let service = service_fn(move |req| {
                    let site = Arc::clone(&site);
                    async move { Ok::<_, Infallible>(site.answer(req).await) }
                });
                // A client that hangs up early is its own business.
                let _ = http1::Builder::new()
                    // The header read timeout (30 s) drops clients that send nothing.
                    .timer(TokioTimer::new())
                    .serve_connection(TokioIo::new(stream), service)
                    .await;
            });
        }
    }
}

type Body = Either<ServeFileSystemResponseBody, String>;

/// What every connection shares.
struct Site {
    files: ServeDir<DefaultServeDirFallback, InsideRoot>,
    /// `/` or `/sub/path/`.
    prefix: String,
    log: bool,
}

impl Site {
    async fn answer(&self, req: Request<Incoming>) -> Response<Body> {
        let (method, target) = (req.method().clone(), req.uri().clone());
        let mut response = self.route(req).await;
        let headers = response.headers_mut();
        headers.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-cache"));
        headers.insert(
            header::X_CONTENT_TYPE_OPTIONS,
            HeaderValue::from_static("nosniff"),
        );
        if self.log {
            eprintln!("{method} {target} -> {}", response.status().as_u16());
        }
        response
    }

    /// Strips the mount prefix and hands the rest to `ServeDir`.
    async fn route(&self, mut req: Request<Incoming>) -> Response<Body> {
        let path = req.uri().path();
        // `/sub` for a server mounted at `/sub/`: the page's relative URLs need the slash.
        if format!("{path}/") == self.prefix {
            return plain(StatusCode::TEMPORARY_REDIRECT, Some(&self.prefix));
        }
        let Some(rest) = path.strip_prefix(&self.prefix[..self.prefix.len() - 1]) else {
            return plain(StatusCode::NOT_FOUND, None);
        };
        if !rest.starts_with('/') {
            // `/subway` under `/sub/`.
            return plain(StatusCode::NOT_FOUND, None);
        }
        let inner = match req.uri().query() {
            Some(query) => format!("{rest}?{query}"),
            None => rest.to_owned(),
        };
        let Ok(inner) = inner.parse::<Uri>() else {
            return plain(StatusCode::BAD_REQUEST, None);
        };
        *req.uri_mut() = inner;
        // `call` answers a missing or unreadable file with 404 and any other I/O error with 500.
        // (`ServeDir` is always ready: without a fallback there is nothing to wait for.)
        match self.files.clone().call(req).await {
            Ok(response) => response.map(Either::Left),
            Err(never) => match never {},
        }
    }
}

/// A short text response, with a `Location` for a redirect.
fn plain(status: StatusCode, location: Option<&str>) -> Response<Body> {
    let mut response = Response::new(Either::Right(format!("{status}\n")));
    *response.status_mut() = status;
    let headers = response.headers_mut();
    headers.insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("text/plain; charset=utf-8"),
    );
    if let Some(location) = location.and_then(|l| HeaderValue::from_str(l).ok()) {
        headers.insert(header::LOCATION, location);
    }
    response
}

/// The file system, less whatever lies outside the root once symlinks are resolved: `ServeDir`
/// already refuses `..`, but follows a link that points elsewhere.
#[derive(Clone, Debug)]
struct InsideRoot(Arc<PathBuf>);

impl InsideRoot {
    async fn real_path(&self, path: PathBuf) -> io::Result<PathBuf> {
        match tokio::fs::canonicalize(&path).await {
            Ok(real) if real.starts_with(&*self.0) => Ok(real),
            _ => Err(io::ErrorKind::NotFound.into()),
        }
    }
}

impl Backend for InsideRoot {
    type File = <TokioBackend as Backend>::File;
    type Metadata = <TokioBackend as Backend>::Metadata;
    type OpenFuture = std::pin::Pin<Box<dyn Future<Output = io::Result<Self::File>> + Send>>;
    type MetadataFuture =
        std::pin::Pin<Box<dyn Future<Output = io::Result<Self::Metadata>> + Send>>;

    fn open(&self, path: PathBuf) -> Self::OpenFuture {
        let this = self.clone();
        Box::pin(async move { TokioBackend.open(this.real_path(path).await?).await })
    }

    fn metadata(&self, path: PathBuf) -> Self::MetadataFuture {
        let this = self.clone();
        Box::pin(async move { TokioBackend.metadata(this.real_path(path).await?).await })
    }
}

#[cfg(test)]
mod tests {
    //! Black-box, over TCP: raw requests, so that `..` and odd escapes reach the server as sent.

    use std::fs;
    use std::io::{Read, Write};
    use std::net::TcpStream;

    use super::*;

    /// A throwaway site: index.html, pkg/app_bg.wasm, a file with a space, a symlink out of the
    /// root, and a secret beside the root.
    fn site(name: &str) -> (PathBuf, PathBuf) {
        let base = std::env::temp_dir().join(format!("xtask-serve-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&base);
        let root = base.join("dist");
        fs::create_dir_all(root.join("pkg")).unwrap();
        fs::write(root.join("index.html"), "<!doctype html>").unwrap();
        fs::write(root.join("pkg/app_bg.wasm"), b"\0asm").unwrap();
        fs::write(root.join("pkg/app.js"), "export {}").unwrap();
        fs::write(root.join("pkg/my file.js"), "x").unwrap();
        fs::write(base.join("secret.txt"), "no").unwrap();
        std::os::unix::fs::symlink(base.join("secret.txt"), root.join("link.txt")).unwrap();
        std::os::unix::fs::symlink(root.join("pkg"), root.join("pkg-link")).unwrap();
        (base, root)
    }

    /// Serves `root` under `prefix` on a free port; returns its address.
    fn serve(root: &Path, prefix: &str) -> SocketAddr {
        let server = Server::bind("127.0.0.1:0", root, prefix).unwrap();
        let addr = server.local_addr().unwrap();
        server.spawn();
        addr
    }

    struct Reply {
        status: u16,
        head: String,
        body: Vec<u8>,
    }

    impl Reply {
        fn header(&self, name: &str) -> Option<&str> {
            self.head.lines().find_map(|line| {
                let (key, value) = line.split_once(':')?;
                key.eq_ignore_ascii_case(name).then(|| value.trim())
            })
        }
    }

    fn request(addr: SocketAddr, method: &str, target: &str) -> Reply {
        let mut stream = TcpStream::connect(addr).unwrap();
        write!(
            stream,
            "{method} {target} HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n"
        )
        .unwrap();
        let mut reply = Vec::new();
        stream.read_to_end(&mut reply).unwrap();
        let split = reply.windows(4).position(|w| w == b"\r\n\r\n").unwrap();
        let head = String::from_utf8(reply[..split].to_vec()).unwrap();
        let status = head.split(' ').nth(1).unwrap().parse().unwrap();
        Reply {
            status,
            head,
            body: reply[split + 4..].to_vec(),
        }
    }

    fn get(addr: SocketAddr, target: &str) -> Reply {
        request(addr, "GET", target)
    }

    #[test]
    fn serves_files_with_types() {
        let (base, root) = site("types");
        let addr = serve(&root, "/");
        let r = get(addr, "/");
        assert_eq!(r.status, 200);
        assert!(r.header("content-type").unwrap().starts_with("text/html"));
        assert_eq!(r.body, b"<!doctype html>");
        let r = get(addr, "/pkg/app_bg.wasm?v=1");
        assert_eq!(r.status, 200);
        assert_eq!(r.header("content-type"), Some("application/wasm"));
        assert_eq!(r.header("cache-control"), Some("no-cache"));
        assert_eq!(r.body, b"\0asm");
        let js = get(addr, "/pkg/app.js");
        assert!(
            js.header("content-type")
                .unwrap()
                .starts_with("text/javascript")
        );
        assert_eq!(get(addr, "/pkg/my%20file.js").status, 200);
        assert_eq!(get(addr, "/nope.js").status, 404);
        fs::remove_dir_all(base).unwrap();
    }

    #[test]
    fn refuses_traversal() {
        let (base, root) = site("traversal");
        let addr = serve(&root, "/");
        for target in [
            "/../secret.txt",
            "/pkg/../../secret.txt",
            "/%2e%2e/secret.txt",
            "/pkg/..%2F..%2Fsecret.txt",
            "/..\\secret.txt",
            "/%2Fetc%2Fpasswd",
            "/link.txt",
            "/%zz",
            "/a%00b",
        ] {
            let r = get(addr, target);
            assert!(r.status == 400 || r.status == 404, "{target}: {}", r.status);
            assert!(!r.body.starts_with(b"no"), "{target} served the secret");
        }
        // A symlink that stays inside the root is fine.
        assert_eq!(get(addr, "/pkg-link/app_bg.wasm").status, 200);
        fs::remove_dir_all(base).unwrap();
    }

    #[test]
    fn mounts_under_a_prefix() {
        let (base, root) = site("prefix");
        let addr = serve(&root, "/sub/");
        assert_eq!(get(addr, "/sub/").body, b"<!doctype html>");
        assert_eq!(get(addr, "/sub/pkg/app_bg.wasm").status, 200);
        assert_eq!(get(addr, "/pkg/app_bg.wasm").status, 404);
        assert_eq!(get(addr, "/subpkg/app_bg.wasm").status, 404);
        assert_eq!(get(addr, "/sub/../sub/index.html").status, 404);
        for (target, location) in [("/sub", "/sub/"), ("/sub/pkg", "/sub/pkg/")] {
            let r = get(addr, target);
            assert!((300..400).contains(&r.status), "{target}: {}", r.status);
            assert_eq!(r.header("location"), Some(location), "{target}");
        }
        fs::remove_dir_all(base).unwrap();
    }

    #[test]
    fn head_and_other_methods() {
        let (base, root) = site("methods");
        let addr = serve(&root, "/");
        let r = request(addr, "HEAD", "/");
        assert_eq!(r.status, 200);
        assert_eq!(r.header("content-length"), Some("15"));
        assert!(r.body.is_empty());
        let r = request(addr, "POST", "/");
        assert_eq!(r.status, 405);
        assert!(r.header("allow").unwrap().contains("HEAD"));
        fs::remove_dir_all(base).unwrap();
    }
}
