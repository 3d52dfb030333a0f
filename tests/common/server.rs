//! A `relight view` server on a free loopback port for the length of a test, a small basis with
//! lights, ambient and an environment map to serve, and a plain HTTP client.

use relight::view::{Server, Viewer};
use relight::BasisSet;
use std::net::{IpAddr, Ipv4Addr};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;

/// The repository's environment maps (offered with `--maps` in the tests).
pub fn maps_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/env")
}

/// Two spheres on a ground, a point `key` and a directional `sun`, ambient, and the courtyard
/// map at SH order 2: 2 + 1 + 9 = 12 terms, `width`×`height` at 2 spp.
pub fn view_scene(width: u32, height: u32) -> String {
    let map = maps_dir().join("courtyard_256.exr");
    super::two_spheres(width, height, 2).replace("spp =", "sh_order = 2\nspp =")
        + &super::ambient([0.03, 0.04, 0.05])
        + &format!(
            "[environment]\nfile = \"{}\"\nscale = 0.5\nshadows = true\n",
            map.display()
        )
}

pub fn view_basis(width: u32, height: u32) -> BasisSet {
    super::basis(&super::scene(&view_scene(width, height)))
}

/// A server running on its own thread until dropped.
pub struct Running {
    pub server: Arc<Server>,
    pub url: String,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl Running {
    pub fn start(viewer: Viewer) -> Running {
        let server = Arc::new(Server::bind(viewer, IpAddr::V4(Ipv4Addr::LOCALHOST), 0).unwrap());
        let stop = Arc::new(AtomicBool::new(false));
        let thread = {
            let (server, stop) = (server.clone(), stop.clone());
            std::thread::spawn(move || server.run(&stop).unwrap())
        };
        let url = server.url().trim_end_matches('/').to_string();
        Running {
            server,
            url,
            stop,
            thread: Some(thread),
        }
    }
}

impl Drop for Running {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// A response: status, headers (lower-case names), body.
pub struct Answer {
    pub status: u16,
    pub headers: Vec<(String, String)>,
    pub body: Vec<u8>,
}

impl Answer {
    pub fn text(&self) -> String {
        String::from_utf8_lossy(&self.body).into_owned()
    }

    pub fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(n, _)| n.eq_ignore_ascii_case(name))
            .map(|(_, v)| v.as_str())
    }
}

/// An HTTP client that reports every status instead of failing on 4xx.
pub fn agent() -> ureq::Agent {
    ureq::Agent::config_builder()
        .http_status_as_error(false)
        .build()
        .into()
}

fn answer(response: Result<ureq::http::Response<ureq::Body>, ureq::Error>) -> Answer {
    let mut response = response.expect("the request reaches the server");
    let status = response.status().as_u16();
    let headers = response
        .headers()
        .iter()
        .map(|(n, v)| (n.to_string(), v.to_str().unwrap_or("").to_string()))
        .collect();
    let body = response
        .body_mut()
        .with_config()
        .limit(256 << 20)
        .read_to_vec()
        .unwrap();
    Answer {
        status,
        headers,
        body,
    }
}

pub fn get(agent: &ureq::Agent, url: &str) -> Answer {
    answer(agent.get(url).call())
}

pub fn post(agent: &ureq::Agent, url: &str, body: &[u8]) -> Answer {
    answer(agent.post(url).send(body))
}

pub fn post_with(agent: &ureq::Agent, url: &str, header: (&str, &str), body: &[u8]) -> Answer {
    answer(agent.post(url).header(header.0, header.1).send(body))
}
