//! Frame times of `relight view` in a real browser while a slider is dragged: headless Chromium
//! (through WebDriver) moves one slider every animation frame for a few seconds, the page
//! relights as fast as its one-request-in-flight loop allows, and its per-frame log says where
//! the time went. Numbers quoted in docs/viewer.md come from here.
//!
//! `cargo bench --bench view` (needs /usr/bin/chromium and /usr/bin/chromedriver; a minute or
//! two, most of it rendering the three 512² bases). `-- --quick` drags 1 s instead of 4.

#[path = "../tests/common/mod.rs"]
mod fixtures;

use fixtures::server::Running;
use fixtures::webdriver::Browser;
use relight::view::Viewer;
use serde_json::{json, Value};

const SIZE: u32 = 512;

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let seconds = if quick { 1.0 } else { 4.0 };
    let Some(browser) = Browser::start(1400, 900) else {
        eprintln!("view bench: needs chromium and chromedriver");
        return;
    };
    println!(
        "relight view, {SIZE}×{SIZE}, one slider moved every animation frame for {seconds} s \
         (medians, p95 in brackets; ms)"
    );
    println!(
        "| K | slider | frames | frame interval | busy per frame | move → image | lighting | sum | background | encode | transfer | draw |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    for (terms, slider) in [
        (4, "#light-0-ev"),
        (25, "#environment-yaw"),
        (81, "#environment-yaw"),
    ] {
        let basis = fixtures::basis(&fixtures::scene(&scene(terms)));
        assert_eq!(basis.terms.len(), terms, "the scene has {terms} terms");
        let server = Running::start(Viewer::new(basis, None).unwrap());
        browser.goto(&server.url);
        let result = drag(&browser, slider, seconds);
        report(terms, slider, &result);
    }
    browser_side(&browser);
}

/// The other place the sum could run: in the page. Times a plain JavaScript weighted sum over
/// K Float32Array images (what a CPU fallback would do), and says what WebGL2 the browser has
/// (headless Chromium here renders WebGL with SwiftShader, on the same two cores).
fn browser_side(browser: &Browser) {
    let v = browser.run(
        "const n = 3 * 512 * 512, out = [];
         const gl = document.createElement('canvas').getContext('webgl2');
         const dbg = gl && gl.getExtension('WEBGL_debug_renderer_info');
         const renderer = gl ? (dbg ? gl.getParameter(dbg.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER)) : 'none';
         for (const k of [4, 25, 81]) {
           const images = Array.from({ length: k }, (_, j) => new Float32Array(n).fill(j * 1e-3));
           const w = Float32Array.from({ length: k }, (_, j) => 1 / (j + 1));
           const sum = new Float32Array(n), times = [];
           for (let rep = 0; rep < 5; rep++) {
             const t0 = performance.now();
             sum.fill(0);
             for (let j = 0; j < k; j++) { const im = images[j], wj = w[j]; for (let i = 0; i < n; i++) sum[i] += wj * im[i]; }
             times.push(performance.now() - t0);
           }
           times.sort((a, b) => a - b);
           out.push([k, times[2], sum[7]]);
         }
         return { renderer, sums: out };",
        json!([]),
    );
    println!(
        "\nin the page instead (JavaScript, one thread; WebGL2 renderer: {}):",
        v["renderer"]
    );
    for row in v["sums"].as_array().unwrap() {
        println!(
            "  K = {}: weighted sum {:.1} ms (median of 5)",
            row[0],
            row[1].as_f64().unwrap()
        );
    }
}

/// The scenes: K = 4 is the demo (three lights and ambient); K = 25 and 81 are the
/// environment alone (the courtyard map, with shadows) at SH order 4 and 8.
fn scene(terms: usize) -> String {
    let size = format!("width = {SIZE}\nheight = {SIZE}\nspp = 1\n");
    if terms == 4 {
        let demo = relight::demo::SCENE;
        let start = demo.find("width").unwrap();
        let end = demo[start..].find("[camera]").unwrap() + start;
        return format!("{}{size}\n{}", &demo[..start], &demo[end..]);
    }
    let order = (terms as f64).sqrt() as u32 - 1;
    let map = fixtures::server::maps_dir().join("courtyard.exr");
    fixtures::header(SIZE, SIZE, 1, "sobol", [0.0, 1.5, 6.0], [0.0, 0.0, 0.0])
        .replace("spp =", &format!("sh_order = {order}\nspp ="))
        + &fixtures::lambert("chalk", [0.8, 0.75, 0.7])
        + &fixtures::phong("plastic", [0.4, 0.1, 0.08], [0.4, 0.4, 0.4], 30.0)
        + &fixtures::sphere([-0.9, 0.0, 0.0], 0.8, "chalk")
        + &fixtures::sphere([0.9, -0.2, 0.5], 0.6, "plastic")
        + &fixtures::ground(-0.8, "chalk")
        + &format!(
            "[environment]\nfile = \"{}\"\nshadows = true\n",
            map.display()
        )
}

/// Drags `slider` through its range for `seconds`: one step per animation frame, each an
/// `input` event as a pointer drag makes. Returns the page's frame log and the input times.
fn drag(browser: &Browser, slider: &str, seconds: f64) -> Value {
    browser.run_async(
        "const [css, seconds] = arguments; const done = arguments[arguments.length - 1];
         (async () => {
           while (!window.relight || relight.frames < 1) await new Promise((r) => setTimeout(r, 10));
           await relight.idle();
           const s = document.querySelector(css), lo = +s.min, hi = +s.max;
           const first = relight.log.length, inputs = [];
           const t0 = performance.now();
           await new Promise((resolve) => {
             const step = (now) => {
               const phase = ((now - t0) / 1000) % 2;
               s.value = lo + (hi - lo) * (phase < 1 ? phase : 2 - phase);
               inputs.push(performance.now());
               s.dispatchEvent(new Event('input'));
               if (now - t0 < seconds * 1000) requestAnimationFrame(step); else resolve();
             };
             requestAnimationFrame(step);
           });
           await relight.idle();
           done({ frames: relight.log.slice(first), inputs });
         })();",
        json!([slider, seconds]),
    )
}

fn report(terms: usize, slider: &str, result: &Value) {
    let frames = result["frames"].as_array().unwrap();
    let inputs: Vec<f64> = result["inputs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let field = |k: &str| -> Vec<f64> {
        frames
            .iter()
            .map(|f| f[k].as_f64().unwrap_or(0.0))
            .collect()
    };
    let (start, total) = (field("start"), field("total"));
    let end: Vec<f64> = start.iter().zip(&total).map(|(s, t)| s + t).collect();
    let intervals: Vec<f64> = end.windows(2).map(|w| w[1] - w[0]).collect();
    // The image a move shows first is that of the first request sent after it.
    let latency: Vec<f64> = inputs
        .iter()
        .filter_map(|&t| start.iter().position(|&s| s >= t).map(|i| end[i] - t))
        .collect();
    let server: Vec<f64> = frames
        .iter()
        .map(|f| {
            ["lighting", "sum", "background", "encode"]
                .iter()
                .map(|k| f[*k].as_f64().unwrap_or(0.0))
                .sum()
        })
        .collect();
    let transfer: Vec<f64> = field("request")
        .iter()
        .zip(&server)
        .map(|(r, s)| r - s)
        .collect();
    let cell = |xs: &[f64]| format!("{:.1} [{:.1}]", percentile(xs, 0.5), percentile(xs, 0.95));
    println!(
        "| {terms} | `{slider}` | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
        frames.len(),
        cell(&intervals),
        cell(&total),
        cell(&latency),
        cell(&field("lighting")),
        cell(&field("sum")),
        cell(&field("background")),
        cell(&field("encode")),
        cell(&transfer),
        cell(&field("draw")),
    );
}

fn percentile(xs: &[f64], q: f64) -> f64 {
    if xs.is_empty() {
        return f64::NAN;
    }
    let mut s = xs.to_vec();
    s.sort_by(f64::total_cmp);
    s[((s.len() - 1) as f64 * q).round() as usize]
}
