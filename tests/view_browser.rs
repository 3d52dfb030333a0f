//! `relight view` in a real browser: headless Chromium, driven through WebDriver, loads a
//! basis, a user moves sliders, mutes a light, loads a lighting file and undoes; after each step
//! the pixels on the page's canvas are read back and compared with `relight apply` (the binary)
//! of the lighting the page would save.
//!
//! The comparison is exact: the server sends the sRGB bytes of the PNG `apply` writes, and a 2D
//! canvas keeps `putImageData` bytes as given (opaque pixels, sRGB canvas, no colour
//! management of ImageData), so the display's 8-bit rounding happens once, on the server, in
//! the same function for both.
//!
//! Needs /usr/bin/chromium and /usr/bin/chromedriver (`.ci/run` installs them and sets
//! `RELIGHT_BROWSER_TESTS=require`, so there a missing browser fails instead of skipping).

mod common;

use common::server::{maps_dir, view_basis, Running};
use common::webdriver::{decode, Browser, ARROW_LEFT, ARROW_RIGHT};
use relight::view::Viewer;
use relight::{BasisSet, Precision};
use serde_json::{json, Value};
use std::path::Path;
use std::process::Command;

const W: u32 = 64;
const H: u32 = 48;

/// Waits for the page to have drawn a frame and to have none in flight; the lighting it shows.
fn idle(browser: &Browser) -> Value {
    browser.run_async(
        "const done = arguments[arguments.length - 1];
         (async () => {
           while (!window.relight || relight.frames < 1) await new Promise((r) => setTimeout(r, 10));
           done(await relight.idle());
         })();",
        json!([]),
    )
}

/// The canvas' RGB bytes, and the page's error line (empty when none).
fn pixels(browser: &Browser) -> (Vec<u8>, String) {
    let v = browser.run(
        "const c = document.getElementById('canvas');
         const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
         let s = '';
         for (let i = 0; i < d.length; i += 0x8000) s += String.fromCharCode.apply(null, d.subarray(i, i + 0x8000));
         return [c.width, c.height, btoa(s), document.getElementById('error').textContent];",
        json!([]),
    );
    assert_eq!(
        (v[0].as_u64(), v[1].as_u64()),
        (Some(W as u64), Some(H as u64))
    );
    let rgba = decode(&v[2]);
    assert!(rgba.chunks_exact(4).all(|p| p[3] == 255));
    let rgb = rgba
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    (rgb, v[3].as_str().unwrap().to_string())
}

/// `relight apply BASIS LIGHTING -o OUT.png --exposure E`, run as a user would, as RGB bytes.
fn apply(basis: &Path, lighting: &str, exposure: f64, dir: &Path) -> Vec<u8> {
    let (toml, png) = (dir.join("lighting.toml"), dir.join("apply.png"));
    std::fs::write(&toml, lighting).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_relight"))
        .args([
            "apply".as_ref(),
            basis.as_os_str(),
            toml.as_os_str(),
            "-o".as_ref(),
            png.as_os_str(),
        ])
        .arg(format!("--exposure={exposure}"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    image::open(&png).unwrap().to_rgb8().into_raw()
}

/// The page shows what `apply` makes of the lighting it would save, byte for byte.
fn assert_page_is_apply(browser: &Browser, basis: &Path, dir: &Path, step: &str) -> Value {
    let shown = idle(browser);
    let saved = browser.run("return relight.lightingToml();", json!([]));
    assert_eq!(
        saved, shown["lighting"],
        "{step}: Save lighting writes the lighting shown"
    );
    let (rgb, error) = pixels(browser);
    assert_eq!(error, "", "{step}");
    let expected = apply(
        basis,
        saved.as_str().unwrap(),
        shown["exposure"].as_f64().unwrap(),
        dir,
    );
    assert_eq!(rgb.len(), expected.len(), "{step}");
    let differing = rgb.iter().zip(&expected).filter(|(a, b)| a != b).count();
    assert_eq!(
        differing, 0,
        "{step}: {differing} bytes differ from `relight apply`\n{saved}"
    );
    shown
}

#[test]
fn the_page_shows_what_apply_writes_for_the_lighting_it_saves() {
    let Some(browser) = Browser::start(1200, 800) else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let basis_path = dir.path().join("basis.exr");
    view_basis(W, H).save(&basis_path, Precision::F32).unwrap();
    let viewer = Viewer::new(BasisSet::load(&basis_path).unwrap(), Some(&maps_dir())).unwrap();
    let server = Running::start(viewer);
    browser.goto(&server.url);
    let first = assert_page_is_apply(
        &browser,
        &basis_path,
        dir.path(),
        "the scene's own lighting",
    );
    let (first_pixels, _) = pixels(&browser);

    // Drag as a user does with the keyboard: each arrow press moves a slider one step and
    // fires its input and change events.
    browser.send_keys("#light-0-ev", &ARROW_RIGHT.repeat(6)); // key light +0.3 EV
    browser.send_keys("#environment-yaw", &ARROW_RIGHT.repeat(40)); // environment +20°
    browser.send_keys("#exposure", &ARROW_LEFT.repeat(10)); // display −0.5 EV
    browser.click("#light-1 button[title=mute]"); // mute the sun
    let moved = assert_page_is_apply(&browser, &basis_path, dir.path(), "after the sliders");
    let lighting = moved["lighting"].as_str().unwrap();
    assert!(lighting.contains("exposure = 0.3"), "{lighting}");
    assert!(
        lighting.contains("rotation = { yaw = 20.0, pitch = 0.0, roll = 0.0 }"),
        "{lighting}"
    );
    assert!(
        lighting.contains(
            "[light.\"sun\"]\nirradiance = 2.0\ncolor = [1.0, 1.0, 0.9]\nenabled = false"
        ),
        "{lighting}"
    );
    assert_eq!(moved["exposure"].as_f64(), Some(-0.5));
    assert_ne!(pixels(&browser).0, first_pixels, "the image changed");

    // Kelvin instead of a colour, and solo: only the key light and the unsoloable terms.
    browser.run(
        "const m = document.getElementById('light-0-mode'); m.value = 'kelvin';
         m.dispatchEvent(new Event('change'));",
        json!([]),
    );
    browser.send_keys("#light-0-kelvin", &ARROW_LEFT.repeat(20)); // 6500 K → 5500 K
    browser.click("#light-0 button[title=solo]");
    let warm = assert_page_is_apply(&browser, &basis_path, dir.path(), "kelvin and solo");
    assert!(
        warm["lighting"]
            .as_str()
            .unwrap()
            .contains("temperature = 5500.0"),
        "{}",
        warm["lighting"]
    );

    // Load lighting: the file's values become the controls, and the page shows them.
    let file =
        "[light.key]\nintensity = 9.5\ncolor = [0.2, 0.4, 1.0]\n[light.sun]\nenabled = true\n\
                [environment]\nscale = 0.125\n";
    let loaded = browser.run_async(
        "const done = arguments[arguments.length - 1];
         relight.loadLighting(arguments[0]).then(() => relight.idle()).then(done);",
        json!([file]),
    );
    let loaded_text = loaded["lighting"].as_str().unwrap();
    assert!(
        loaded_text.contains("intensity = 9.5\ncolor = [0.2, 0.4, 1.0]"),
        "{loaded_text}"
    );
    assert!(loaded_text.contains("scale = 0.125"), "{loaded_text}");
    assert_page_is_apply(&browser, &basis_path, dir.path(), "after Load lighting");

    // Undo returns to the lighting before the load.
    browser.click("#undo");
    let undone = assert_page_is_apply(&browser, &basis_path, dir.path(), "after Undo");
    assert_eq!(undone["lighting"], warm["lighting"]);
    assert_ne!(first["lighting"], undone["lighting"]);

    // A screenshot is the page's viewport.
    let viewport = browser.run("return [innerWidth, innerHeight];", json!([]));
    let shot = image::load_from_memory(&browser.screenshot()).unwrap();
    assert_eq!(
        (Some(shot.width() as u64), Some(shot.height() as u64)),
        (viewport[0].as_u64(), viewport[1].as_u64())
    );
}
