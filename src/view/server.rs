//! The HTTP side of `relight view`: one page and a few endpoints, bound to loopback unless the
//! user names another address. Every request passes the host and origin guard first; every
//! failure is a status code and one line of text, never a panic that takes the server down.

use super::page::PAGE;
use super::viewer::Viewer;
use crate::error::{Error, Result};
use crate::io::OutputFormat;
use std::io::Read;
use std::net::{IpAddr, SocketAddr};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// The largest request body read (a lighting file): 1 MiB.
pub const MAX_BODY: u64 = 1 << 20;

/// How often the request loop looks at the stop flag.
const POLL: Duration = Duration::from_millis(100);

/// A request, as far as the routes read it.
#[derive(Clone, Debug, Default)]
pub struct Request {
    pub method: String,
    /// The path without the query.
    pub path: String,
    pub query: String,
    pub host: Option<String>,
    pub origin: Option<String>,
    pub body: Vec<u8>,
}

/// A response: status, content type, extra headers and body.
#[derive(Debug)]
pub struct Reply {
    pub status: u16,
    pub content_type: &'static str,
    pub headers: Vec<(String, String)>,
    pub body: Vec<u8>,
}

impl Reply {
    fn ok(content_type: &'static str, body: Vec<u8>) -> Reply {
        Reply {
            status: 200,
            content_type,
            headers: Vec::new(),
            body,
        }
    }

    /// An error: `status` and one line of text.
    pub fn error(status: u16, message: &str) -> Reply {
        let line = crate::error::one_line(message);
        Reply::ok(
            "text/plain; charset=utf-8",
            format!("error: {line}\n").into_bytes(),
        )
        .with_status(status)
    }

    fn with_status(mut self, status: u16) -> Reply {
        self.status = status;
        self
    }

    fn with_header(mut self, name: &str, value: String) -> Reply {
        self.headers.push((name.to_string(), value));
        self
    }
}

/// The server: a [`Viewer`] behind an HTTP listener.
pub struct Server {
    http: tiny_http::Server,
    viewer: Viewer,
    /// The `Host` values this server answers to (`127.0.0.1:P`, `localhost:P`, …).
    hosts: Vec<String>,
    url: String,
}

impl Server {
    /// Binds `host:port` (port 0: any free port). `host` must be an IP address; anything but
    /// a loopback address is the caller's explicit choice (the command line warns).
    pub fn bind(viewer: Viewer, host: IpAddr, port: u16) -> Result<Server> {
        let cannot = |e: &dyn std::fmt::Display| {
            Error::Invalid(format!("cannot listen on {host}:{port}: {e}"))
        };
        let listener =
            std::net::TcpListener::bind(SocketAddr::new(host, port)).map_err(|e| cannot(&e))?;
        no_delay(&listener);
        let http = tiny_http::Server::from_listener(listener, None).map_err(|e| cannot(&e))?;
        let port = http
            .server_addr()
            .to_ip()
            .map(|a| a.port())
            .ok_or_else(|| Error::Invalid("the listener has no IP address".into()))?;
        let shown = match host {
            IpAddr::V6(v6) => format!("[{v6}]:{port}"),
            IpAddr::V4(v4) => format!("{v4}:{port}"),
        };
        let mut hosts = vec![
            format!("127.0.0.1:{port}"),
            format!("localhost:{port}"),
            format!("[::1]:{port}"),
        ];
        if !hosts.contains(&shown) {
            hosts.push(shown.clone());
        }
        Ok(Server {
            http,
            viewer,
            hosts,
            url: format!("http://{shown}/"),
        })
    }

    /// The page's address.
    pub fn url(&self) -> &str {
        &self.url
    }

    pub fn viewer(&self) -> &Viewer {
        &self.viewer
    }

    /// Answers requests until `stop` is set.
    pub fn run(&self, stop: &AtomicBool) -> Result<()> {
        while !stop.load(Ordering::Relaxed) {
            let request = self
                .http
                .recv_timeout(POLL)
                .map_err(|e| Error::Invalid(format!("the listener failed: {e}")))?;
            if let Some(request) = request {
                self.answer(request);
            }
        }
        Ok(())
    }

    /// Reads one request, routes it and sends the reply (a client that hung up is no error).
    fn answer(&self, mut request: tiny_http::Request) {
        let header = |name: &'static str| {
            request
                .headers()
                .iter()
                .find(|h| h.field.equiv(name))
                .map(|h| h.value.as_str().to_string())
        };
        let url = request.url().to_string();
        let (path, query) = url.split_once('?').unwrap_or((&url, ""));
        let mut parsed = Request {
            method: request.method().as_str().to_string(),
            path: path.to_string(),
            query: query.to_string(),
            host: header("Host"),
            origin: header("Origin"),
            body: Vec::new(),
        };
        let mut body = Vec::new();
        let read = request
            .as_reader()
            .take(MAX_BODY + 1)
            .read_to_end(&mut body);
        let reply = match read {
            Err(e) => Reply::error(400, &format!("cannot read the request body: {e}")),
            Ok(_) if body.len() as u64 > MAX_BODY => Reply::error(
                413,
                &format!(
                    "the request body is over {MAX_BODY} bytes (a lighting file is far smaller)"
                ),
            ),
            Ok(_) => {
                parsed.body = body;
                self.handle(&parsed)
            }
        };
        let _ = request.respond(to_response(&reply, &reply.body));
    }

    /// The reply to `request`: the guard, then the route.
    pub fn handle(&self, request: &Request) -> Reply {
        if let Some(refusal) = self.guard(request) {
            return refusal;
        }
        route(&self.viewer, request)
    }

    /// Refuses a request whose `Host` is not this server's (DNS rebinding) or whose `Origin`
    /// is another site's (a page elsewhere posting to the viewer).
    fn guard(&self, request: &Request) -> Option<Reply> {
        let Some(host) = &request.host else {
            return Some(Reply::error(400, "the request has no Host header"));
        };
        if !self.hosts.iter().any(|h| h.eq_ignore_ascii_case(host)) {
            return Some(Reply::error(
                403,
                &format!(
                    "host '{host}' is not this server (it answers to {})",
                    self.hosts.join(", ")
                ),
            ));
        }
        if let Some(origin) = &request.origin {
            let allowed = origin
                .strip_prefix("http://")
                .is_some_and(|o| self.hosts.iter().any(|h| h.eq_ignore_ascii_case(o)));
            if !allowed {
                return Some(Reply::error(
                    403,
                    &format!("requests from origin '{origin}' are refused: only this server's own page may call it"),
                ));
            }
        }
        None
    }
}

/// Sets TCP_NODELAY on the listener, which Linux hands down to every accepted connection: the
/// server writes a reply's headers and body separately, and with Nagle's algorithm on a kept-
/// alive connection the body waited for the client's delayed ACK (40 ms a frame, measured).
fn no_delay(listener: &std::net::TcpListener) {
    #[cfg(target_os = "linux")]
    {
        use std::os::fd::AsRawFd;
        let on: libc::c_int = 1;
        // SAFETY: a valid socket descriptor, and a pointer to a c_int of the size passed.
        let _ = unsafe {
            libc::setsockopt(
                listener.as_raw_fd(),
                libc::IPPROTO_TCP,
                libc::TCP_NODELAY,
                (&on as *const libc::c_int).cast(),
                std::mem::size_of::<libc::c_int>() as libc::socklen_t,
            )
        };
    }
    #[cfg(not(target_os = "linux"))]
    let _ = listener;
}

/// The endpoints.
const ENDPOINTS: &str = "GET /, GET /api/info, POST /api/render, POST /api/lighting, \
                         POST /api/image.png, POST /api/image.exr";

fn route(viewer: &Viewer, request: &Request) -> Reply {
    let result = match (request.method.as_str(), request.path.as_str()) {
        ("GET", "/" | "/index.html") => no_query(request).map(|()| page()),
        ("GET", "/api/info") => no_query(request)
            .map(|()| Reply::ok("application/json", viewer.info().to_string().into_bytes())),
        ("POST", "/api/render") => render(viewer, request),
        ("POST", "/api/lighting") => no_query(request).and_then(|()| {
            let json = viewer.lighting_json(body_text(request)?)?;
            Ok(Reply::ok("application/json", json.to_string().into_bytes()))
        }),
        ("POST", "/api/image.png") => image(viewer, request, OutputFormat::Png),
        ("POST", "/api/image.exr") => image(viewer, request, OutputFormat::Exr),
        (_, "/" | "/index.html" | "/api/info") => {
            return Reply::error(
                405,
                &format!("{} {} is not served: use GET", request.method, request.path),
            )
        }
        (_, "/api/render" | "/api/lighting" | "/api/image.png" | "/api/image.exr") => {
            return Reply::error(
                405,
                &format!(
                    "{} {} is not served: use POST",
                    request.method, request.path
                ),
            )
        }
        _ => {
            return Reply::error(
                404,
                &format!(
                    "no endpoint {} {} (endpoints: {ENDPOINTS})",
                    request.method, request.path
                ),
            )
        }
    };
    result.unwrap_or_else(|e| Reply::error(400, &e.to_string()))
}

fn page() -> Reply {
    Reply::ok("text/html; charset=utf-8", PAGE.as_bytes().to_vec())
        // Nothing but this server: the page and its script are inline, the image comes from
        // the API.
        .with_header(
            "Content-Security-Policy",
            "default-src 'none'; script-src 'unsafe-inline'; style-src 'unsafe-inline'; \
             connect-src 'self'; img-src 'self' blob: data:"
                .into(),
        )
}

/// `POST /api/render?exposure=EV` with lighting TOML: the frame as RGBA bytes, with its size
/// and where the server's time went in headers.
fn render(viewer: &Viewer, request: &Request) -> Result<Reply> {
    let exposure = exposure(request)?;
    let (rgba, t) = viewer.frame(body_text(request)?, exposure)?;
    let meta = &viewer.basis().meta;
    Ok(Reply::ok("application/octet-stream", rgba)
        .with_header("X-Relight-Width", meta.width.to_string())
        .with_header("X-Relight-Height", meta.height.to_string())
        .with_header(
            "X-Relight-Timing",
            format!(
                "lighting={:.3};sum={:.3};background={:.3};encode={:.3}",
                t.lighting, t.sum, t.background, t.encode
            ),
        ))
}

/// `POST /api/image.png?exposure=EV` or `/api/image.exr` with lighting TOML: the file.
fn image(viewer: &Viewer, request: &Request, format: OutputFormat) -> Result<Reply> {
    let exposure = exposure(request)?;
    let bytes = viewer.image_file(body_text(request)?, exposure, format)?;
    let (content_type, name) = match format {
        OutputFormat::Png => ("image/png", "relit.png"),
        OutputFormat::Exr => ("image/x-exr", "relit.exr"),
    };
    Ok(Reply::ok(content_type, bytes).with_header(
        "Content-Disposition",
        format!("attachment; filename=\"{name}\""),
    ))
}

/// The query's `exposure` (default 0); any other key is an error.
fn exposure(request: &Request) -> Result<f32> {
    let mut exposure = 0.0;
    for pair in request.query.split('&').filter(|p| !p.is_empty()) {
        match pair.split_once('=') {
            Some(("exposure", v)) => {
                exposure = v
                    .parse::<f32>()
                    .map_err(|_| Error::Invalid(format!("exposure: '{v}' is not a number")))?;
            }
            _ => {
                return Err(Error::Invalid(format!(
                    "unknown query parameter '{pair}' (only exposure=EV)"
                )))
            }
        }
    }
    Ok(exposure)
}

fn no_query(request: &Request) -> Result<()> {
    if request.query.is_empty() {
        Ok(())
    } else {
        Err(Error::Invalid(format!(
            "{} takes no query, got '{}'",
            request.path, request.query
        )))
    }
}

fn body_text(request: &Request) -> Result<&str> {
    std::str::from_utf8(&request.body)
        .map_err(|_| Error::Invalid("the lighting in the request body is not UTF-8".into()))
}

/// The response for `reply`, reading the body from `body` (the reply's bytes): a slice, so that
/// `io::copy` hands the whole body to the socket in one write (from a `Cursor` it went in 8 KiB
/// pieces, a segment each with TCP_NODELAY).
fn to_response<'a>(reply: &Reply, body: &'a [u8]) -> tiny_http::Response<&'a [u8]> {
    let headers = [
        ("Content-Type", reply.content_type),
        ("Cache-Control", "no-store"),
    ]
    .into_iter()
    .chain(reply.headers.iter().map(|(n, v)| (n.as_str(), v.as_str())))
    .filter_map(|(name, value)| tiny_http::Header::from_bytes(name, value).ok())
    .collect();
    // Content-Length, never chunked: the page reads whole frames.
    tiny_http::Response::new(reply.status.into(), headers, body, Some(body.len()), None)
        .with_chunked_threshold(usize::MAX)
}
