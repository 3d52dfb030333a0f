//! `relight view`'s server over real loopback sockets: every endpoint with good and bad input,
//! the host/origin guard, 1000 rapid updates, and the exactness the page relies on (a frame is
//! the PNG `relight apply` writes, byte for byte).

mod common;

use common::server::{agent, get, maps_dir, post, post_with, view_basis, Answer, Running};
use relight::io::{save_image, to_srgb8};
use relight::view::{Viewer, MAX_BODY};
use relight::{BasisSet, Lighting};
use std::io::{Read, Write};
use std::sync::OnceLock;

const W: u32 = 40;
const H: u32 = 30;

/// One basis for every test of this file (rendering it is the slow part).
fn basis() -> &'static BasisSet {
    static BASIS: OnceLock<BasisSet> = OnceLock::new();
    BASIS.get_or_init(|| view_basis(W, H))
}

fn running() -> Running {
    Running::start(Viewer::new(basis().clone(), Some(&maps_dir())).unwrap())
}

/// The image `relight apply` makes of `lighting` (a lighting file's text).
fn applied(lighting: &str) -> relight::Image {
    let rig = Lighting::from_toml(lighting, "l.toml")
        .unwrap()
        .apply(&basis().rig)
        .unwrap();
    basis().relight_rig(&rig).unwrap()
}

/// The RGB bytes of an RGBA frame.
fn rgb(rgba: &[u8]) -> Vec<u8> {
    assert!(rgba.chunks_exact(4).all(|p| p[3] == 255), "alpha is opaque");
    rgba.chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect()
}

/// A one-line error with `status` whose text contains `needle`.
fn assert_error(answer: &Answer, status: u16, needle: &str) {
    let text = answer.text();
    assert_eq!(answer.status, status, "{text}");
    assert!(
        text.starts_with("error: ") && text.trim_end().lines().count() == 1,
        "{text:?}"
    );
    assert!(text.contains(needle), "{text:?} lacks {needle:?}");
}

const LIGHTING: &str = "[light.key]\nintensity = 12.5\nexposure = 1.0\ntemperature = 3200.0\n\
                        [light.sun]\nenabled = false\n[ambient]\ncolor = [0.1, 0.05, 0.02]\n\
                        [environment]\nscale = 0.25\nrotation = { yaw = 30.0, pitch = -10.0, roll = 5.0 }\n";

#[test]
fn a_frame_is_the_png_apply_writes_byte_for_byte() {
    let s = running();
    let a = agent();
    for exposure in ["0.0", "-1.5", "2.25"] {
        let frame = post(
            &a,
            &format!("{}/api/render?exposure={exposure}", s.url),
            LIGHTING.as_bytes(),
        );
        assert_eq!(frame.status, 200, "{}", frame.text());
        assert_eq!(frame.header("x-relight-width"), Some("40"));
        assert_eq!(frame.header("x-relight-height"), Some("30"));
        assert!(frame.header("x-relight-timing").unwrap().contains("sum="));
        let expected = to_srgb8(&applied(LIGHTING), exposure.parse().unwrap());
        assert_eq!(rgb(&frame.body), expected.into_raw(), "exposure {exposure}");
    }
}

#[test]
fn saved_images_are_the_files_apply_writes() {
    let s = running();
    let a = agent();
    let dir = tempfile::tempdir().unwrap();
    for (ext, exposure) in [("png", 1.5f32), ("exr", 0.0)] {
        let answer = post(
            &a,
            &format!("{}/api/image.{ext}?exposure={exposure}", s.url),
            LIGHTING.as_bytes(),
        );
        assert_eq!(answer.status, 200, "{}", answer.text());
        assert!(answer
            .header("content-disposition")
            .unwrap()
            .contains(&format!("relit.{ext}")));
        let path = dir.path().join(format!("apply.{ext}"));
        save_image(&applied(LIGHTING), &path, exposure).unwrap();
        assert_eq!(answer.body, std::fs::read(&path).unwrap(), "{ext}");
    }
}

#[test]
fn the_page_and_the_info_describe_the_basis() {
    let s = running();
    let a = agent();
    let page = get(&a, &format!("{}/", s.url));
    assert_eq!(page.status, 200);
    assert!(page
        .header("content-type")
        .unwrap()
        .starts_with("text/html"));
    let csp = page.header("content-security-policy").unwrap();
    assert!(
        csp.contains("default-src 'none'") && csp.contains("connect-src 'self'"),
        "{csp}"
    );
    // Self-contained: no address of any other server anywhere in the page.
    let html = page.text();
    assert!(!html.contains("http://") && !html.contains("https://") && !html.contains("//cdn"));
    let info: serde_json::Value =
        serde_json::from_slice(&get(&a, &format!("{}/api/info", s.url)).body).unwrap();
    assert_eq!(
        (info["width"].as_u64(), info["height"].as_u64()),
        (Some(40), Some(30))
    );
    assert_eq!(info["terms"].as_u64(), Some(basis().terms.len() as u64));
    let lights = info["rig"]["lights"].as_array().unwrap();
    let names: Vec<_> = lights.iter().map(|l| l["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["key", "sun"]);
    assert_eq!(lights[0]["key"], "intensity");
    assert_eq!(lights[0]["unit"], "W/sr");
    assert_eq!(lights[1]["key"], "irradiance");
    // The shortest decimal of the f32s: the page writes these digits back into TOML.
    assert_eq!(lights[0]["value"].as_f64(), Some(30.0));
    assert_eq!(info["rig"]["environment"]["scale"].as_f64(), Some(0.5));
    assert_eq!(info["rig"]["ambient"]["color"][1].as_f64(), Some(0.04));
    let maps: Vec<_> = info["maps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["name"].as_str().unwrap())
        .collect();
    assert!(
        maps.contains(&"courtyard_256.exr") && maps.contains(&"city.exr"),
        "{maps:?}"
    );
}

#[test]
fn a_loaded_lighting_comes_back_as_the_controls_read_it() {
    let s = running();
    let a = agent();
    let answer = post(&a, &format!("{}/api/lighting", s.url), LIGHTING.as_bytes());
    assert_eq!(answer.status, 200, "{}", answer.text());
    let rig: serde_json::Value = serde_json::from_slice(&answer.body).unwrap();
    // intensity 12.5 × 2^1; the colour is the 3200 K blackbody's.
    assert_eq!(rig["lights"][0]["value"].as_f64(), Some(25.0));
    let blackbody = relight::light::blackbody_rgb(3200.0);
    assert_eq!(
        rig["lights"][0]["color"][2].as_f64().unwrap() as f32,
        blackbody.z
    );
    assert_eq!(rig["lights"][1]["enabled"], false);
    let rotation: Vec<f64> = rig["environment"]["rotation"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    // yaw/pitch/roll recovered from the f32 matrix: within 1e-3° (f32 rounding of the matrix,
    // about 6e-8 rad ≈ 3.4e-6°, amplified at most ~1/cos(pitch) ≈ 1.02 by the decomposition).
    for (got, want) in rotation.iter().zip([30.0, -10.0, 5.0]) {
        assert!((got - want).abs() < 1e-3, "{rotation:?}");
    }
}

#[test]
fn a_map_from_the_folder_relights_as_apply_with_that_file() {
    let s = running();
    let a = agent();
    let city = maps_dir().join("city.exr").canonicalize().unwrap();
    let lighting = format!(
        "[environment]\nfile = \"{}\"\nscale = 0.01\n",
        city.display()
    );
    let frame = post(&a, &format!("{}/api/render", s.url), lighting.as_bytes());
    assert_eq!(frame.status, 200, "{}", frame.text());
    assert_eq!(
        rgb(&frame.body),
        to_srgb8(&applied(&lighting), 0.0).into_raw()
    );
    // Again, from the viewer's cache: the same bytes.
    let again = post(&a, &format!("{}/api/render", s.url), lighting.as_bytes());
    assert_eq!(again.body, frame.body);
    // A map that is not in the folder is refused, whatever the file system holds.
    let elsewhere = format!(
        "[environment]\nfile = \"{}\"\n",
        std::env::current_dir()
            .unwrap()
            .join("Cargo.toml")
            .display()
    );
    assert_error(
        &post(&a, &format!("{}/api/render", s.url), elsewhere.as_bytes()),
        400,
        "is not one of the maps offered",
    );
}

#[test]
fn bad_input_is_a_one_line_error_never_a_panic() {
    let s = running();
    let a = agent();
    let render = format!("{}/api/render", s.url);
    let cases: &[(&str, &[u8], u16, &str)] = &[
        (
            "unknown light",
            b"[light.kee]\nintensity = 1.0\n",
            400,
            "no light named 'kee' in the basis (known: key, sun)",
        ),
        (
            "NaN intensity",
            b"[light.key]\nintensity = nan\n",
            400,
            "`light.key.intensity`: must be a finite number",
        ),
        (
            "negative",
            b"[light.key]\nintensity = -1.0\n",
            400,
            "light.key.intensity",
        ),
        (
            "re-render",
            b"[light.key]\nposition = [0.0, 1.0, 0.0]\n",
            400,
            "needs a re-render",
        ),
        (
            "occlusion",
            b"[environment]\nshadows = false\n",
            400,
            "needs a re-render",
        ),
        ("bad TOML", b"[light.key\n", 400, "lighting:1"),
        (
            "unknown key",
            b"[light.key]\nbrightness = 2.0\n",
            400,
            "unknown field `brightness`",
        ),
        (
            "kelvin",
            b"[light.key]\ntemperature = 100.0\n",
            400,
            "temperature",
        ),
        (
            "exposure overflow",
            b"[light.key]\nintensity = 3e38\nexposure = 64.0\n",
            400,
            "largest f32",
        ),
        (
            "two rotations",
            b"[environment]\nrotation = { yaw = 1.0, axis = [0.0, 1.0, 0.0], degrees = 2.0 }\n",
            400,
            "not both",
        ),
        ("not UTF-8", b"\xff\xfe", 400, "not UTF-8"),
    ];
    for (what, body, status, needle) in cases {
        let answer = post(&a, &render, body);
        assert_error(&answer, *status, needle);
        assert!(!answer.text().contains("panicked"), "{what}");
    }
    for (query, needle) in [
        ("exposure=NaN", "exposure must be a finite"),
        ("exposure=1e9", "exposure must be"),
        ("exposure=warm", "'warm' is not a number"),
        ("gain=2", "unknown query parameter 'gain=2'"),
    ] {
        assert_error(&post(&a, &format!("{render}?{query}"), b""), 400, needle);
    }
    assert_error(
        &get(&a, &format!("{}/api/nothing", s.url)),
        404,
        "no endpoint GET /api/nothing",
    );
    assert_error(&get(&a, &render), 405, "use POST");
    assert_error(
        &post(&a, &format!("{}/api/info", s.url), b""),
        405,
        "use GET",
    );
    assert_error(
        &get(&a, &format!("{}/api/info?x=1", s.url)),
        400,
        "takes no query",
    );
    assert_error(
        &post(
            &a,
            &format!("{}/api/lighting", s.url),
            b"[ambient]\nenabled = 3\n",
        ),
        400,
        "ambient.enabled",
    );
    let huge = vec![b'#'; MAX_BODY as usize + 1];
    assert_error(&post(&a, &render, &huge), 413, "over 1048576 bytes");
    // After all of that the server still answers.
    assert_eq!(post(&a, &render, b"").status, 200);
}

#[test]
fn other_origins_and_hosts_are_refused() {
    let s = running();
    let a = agent();
    let render = format!("{}/api/render", s.url);
    let evil = post_with(&a, &render, ("Origin", "http://evil.example"), b"");
    assert_error(&evil, 403, "origin 'http://evil.example' are refused");
    let https_self = post_with(
        &a,
        &render,
        ("Origin", &s.url.replace("http://", "https://")),
        b"",
    );
    assert_eq!(https_self.status, 403);
    let own = post_with(&a, &render, ("Origin", &s.url), b"");
    assert_eq!(own.status, 200, "{}", own.text());
    let localhost = s.url.replace("127.0.0.1", "localhost");
    assert_eq!(
        post_with(&a, &render, ("Origin", &localhost), b"").status,
        200
    );
    // A page on another name that resolves here (DNS rebinding) sends its own Host.
    let reply = raw(
        &s,
        "GET /api/info HTTP/1.1\r\nHost: evil.example\r\nConnection: close\r\n\r\n",
    );
    assert!(reply.starts_with("HTTP/1.1 403"), "{reply}");
    assert!(
        reply.contains("host 'evil.example' is not this server"),
        "{reply}"
    );
    let reply = raw(&s, "GET /api/info HTTP/1.0\r\n\r\n");
    assert!(
        reply.starts_with("HTTP/1.0 400") || reply.starts_with("HTTP/1.1 400"),
        "{reply}"
    );
    assert!(reply.contains("no Host header"), "{reply}");
}

/// Sends `request` as written and reads the whole reply.
fn raw(s: &Running, request: &str) -> String {
    let address = s.url.trim_start_matches("http://");
    let mut stream = std::net::TcpStream::connect(address).unwrap();
    stream.write_all(request.as_bytes()).unwrap();
    let mut reply = String::new();
    stream.read_to_string(&mut reply).unwrap();
    reply
}

#[test]
fn the_server_survives_1000_rapid_slider_updates() {
    let s = running();
    let a = agent();
    let render = format!("{}/api/render", s.url);
    let mut last = String::new();
    for i in 0..1000 {
        // A drag: the key light's exposure and the environment's yaw move every request.
        last = format!(
            "[light.key]\nexposure = {:?}\n[environment]\nrotation = {{ yaw = {:?} }}\n",
            -2.0 + 4.0 * i as f64 / 999.0,
            0.36 * i as f64
        );
        let answer = post(&a, &render, last.as_bytes());
        assert_eq!(answer.status, 200, "update {i}: {}", answer.text());
        assert_eq!(answer.body.len(), (4 * W * H) as usize, "update {i}");
    }
    let frame = post(&a, &render, last.as_bytes());
    assert_eq!(rgb(&frame.body), to_srgb8(&applied(&last), 0.0).into_raw());
}

#[test]
fn maps_need_a_folder_of_maps_and_an_environment() {
    let empty = tempfile::tempdir().unwrap();
    let e = Viewer::new(basis().clone(), Some(empty.path()))
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("holds no .exr or .hdr map"), "{e}");
    let e = Viewer::new(basis().clone(), Some(&empty.path().join("missing")))
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("cannot list maps"), "{e}");
    let no_env = common::basis(&common::scene(&common::two_spheres(8, 6, 1)));
    let e = Viewer::new(no_env, Some(&maps_dir()))
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("--maps needs a basis with environment terms"),
        "{e}"
    );
}

/// `relight view` as a user starts it: loopback by default, the URL on stdout, the page served,
/// Ctrl-C (SIGINT) a clean stop with status 0; a basis that is not there is one line, status 1.
#[test]
fn the_command_serves_on_loopback_and_stops_cleanly_on_ctrl_c() {
    use std::io::BufRead;
    use std::process::{Command, Stdio};
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("basis.exr");
    basis().save(&path, relight::Precision::F32).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_relight"))
        .args([
            "view".as_ref(),
            path.as_os_str(),
            "--port".as_ref(),
            "0".as_ref(),
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    std::io::BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    assert!(
        line.starts_with("relight view: http://127.0.0.1:"),
        "{line}"
    );
    let url = line
        .split_whitespace()
        .nth(2)
        .unwrap()
        .trim_end_matches('/')
        .to_string();
    let info = get(&agent(), &format!("{url}/api/info"));
    assert_eq!(info.status, 200);
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&out.stderr).contains("relight view: stopped"));

    let missing = Command::new(env!("CARGO_BIN_EXE_relight"))
        .args(["view", "no-such-basis.exr", "--port", "0"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&missing.stderr);
    assert_eq!(missing.status.code(), Some(1));
    assert!(
        stderr.starts_with("error: ") && stderr.lines().count() == 1,
        "{stderr}"
    );
    assert!(stderr.contains("no-such-basis.exr"), "{stderr}");
}

/// A compressed basis is served like any other: its frames are `apply`'s bytes of the same
/// compressed basis (r component images, the term weights mapped to them).
#[test]
fn a_compressed_basis_frames_as_apply_does() {
    let low = basis().compress(relight::basis::Rank::Fixed(4)).unwrap();
    let s = Running::start(Viewer::new(low.clone(), None).unwrap());
    let a = agent();
    let info: serde_json::Value =
        serde_json::from_slice(&get(&a, &format!("{}/api/info", s.url)).body).unwrap();
    assert_eq!(info["stored_images"].as_u64(), Some(4));
    assert_eq!(info["terms"].as_u64(), Some(basis().terms.len() as u64));
    let frame = post(&a, &format!("{}/api/render", s.url), LIGHTING.as_bytes());
    assert_eq!(frame.status, 200, "{}", frame.text());
    let rig = Lighting::from_toml(LIGHTING, "l.toml")
        .unwrap()
        .apply(&low.rig)
        .unwrap();
    let expected = to_srgb8(&low.relight_rig(&rig).unwrap(), 0.0).into_raw();
    assert_eq!(rgb(&frame.body), expected);
}
