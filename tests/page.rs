//! The report page (`bench --report DIR` writes DIR/report.html): what it
//! holds, and how it behaves in a real browser: headless Chromium driven
//! over the DevTools protocol loads it from disk with no console error, the
//! table has a row per table row, a click on a card plays its plan, and a
//! screenshot is not blank. The browser tests skip with a reason where no
//! Chromium is installed, except under PHPUSH_REQUIRE_BROWSER=1 (`.ci/run`).

use std::io::{BufRead, BufReader};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use serde_json::{Value, json};
use tungstenite::stream::MaybeTlsStream;
use tungstenite::{Message, WebSocket};

/// A small bench with trials, its report written once for every test here.
fn report() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("page");
        let _ = std::fs::remove_dir_all(&dir);
        let out = dir.join("r.jsonl");
        let run = Command::new(env!("CARGO_BIN_EXE_phpush"))
            .args(["bench", "scenes/simple", "scenes/fig1", "scenes/papallas"])
            .args([
                "--planners",
                "phia+,ooa",
                "--backend",
                "cpu",
                "--trials",
                "2",
            ])
            .args(["--pose-noise", "0.005", "--out", out.to_str().unwrap()])
            .args(["--report", dir.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        dir
    })
}

/// The JSON the page embeds, and the page's text.
fn page_data() -> (Value, String) {
    let html = std::fs::read_to_string(report().join("report.html")).unwrap();
    let start = html.find("id=\"phpush-data\">").unwrap() + "id=\"phpush-data\">".len();
    let end = start + html[start..].find("</script>").unwrap();
    (serde_json::from_str(&html[start..end]).unwrap(), html)
}

fn lines() -> Vec<Value> {
    std::fs::read_to_string(report().join("r.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

#[test]
fn the_page_holds_every_line_and_row_and_fetches_nothing() {
    let (data, html) = page_data();
    let lines = lines();
    let pairs = data["pairs"].as_array().unwrap();
    assert_eq!(pairs.len(), lines.len());
    // simple, fig1 and papallas × two planners.
    assert_eq!(data["rows"].as_array().unwrap().len(), 6);
    // Each card's states are the line's own, in order.
    for (p, l) in pairs.iter().zip(&lines) {
        assert_eq!(p["planner"], l["planner"]);
        assert_eq!(p["success"], l["success"]);
        let acts = l["actions"].as_array().unwrap();
        assert_eq!(p["actions"].as_array().unwrap().len(), acts.len());
        for (a, b) in p["actions"].as_array().unwrap().iter().zip(acts) {
            let (got, want) = (&a["state"]["t"], &b["state_after"]["target"]);
            for k in 0..2 {
                let d = got[k].as_f64().unwrap() - want[k].as_f64().unwrap();
                assert!(d.abs() <= 5e-5, "{got} against {want}");
            }
        }
    }
    // The charts are inline, and nothing is fetched: no URL but the SVG
    // namespace, no linked file.
    let charts = std::fs::read_dir(report())
        .unwrap()
        .filter(|e| e.as_ref().unwrap().path().extension() == Some("svg".as_ref()))
        .count();
    assert!(charts >= 4);
    assert_eq!(html.matches("<svg").count(), charts);
    let rest = html
        .replace("http://www.w3.org/2000/svg", "")
        .replace("http://www.w3.org/1999/xlink", "");
    for bad in ["http://", "https://", " src=", "<link", "@import", "fetch("] {
        assert!(!rest.contains(bad), "the page holds {bad:?}");
    }
}

/// Chromium's command, if one is installed.
fn chromium() -> Option<&'static str> {
    ["chromium", "chromium-browser", "google-chrome"]
        .into_iter()
        .find(|b| {
            Command::new(b)
                .arg("--version")
                .output()
                .is_ok_and(|o| o.status.success())
        })
}

/// A headless Chromium and one page of it, driven over the DevTools protocol.
struct Browser {
    child: Child,
    ws: WebSocket<MaybeTlsStream<TcpStream>>,
    session: String,
    next_id: u64,
    /// The events read while waiting for answers.
    events: Vec<Value>,
    _profile: tempfile::TempDir,
}

impl Drop for Browser {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Browser {
    fn start(bin: &str) -> Browser {
        let profile = tempfile::tempdir().unwrap();
        let mut child = Command::new(bin)
            .args([
                "--headless",
                "--no-sandbox",
                "--disable-gpu",
                "--no-first-run",
                "--remote-debugging-port=0",
                "--window-size=1280,900",
            ])
            .arg(format!("--user-data-dir={}", profile.path().display()))
            .arg("about:blank")
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let stderr = BufReader::new(child.stderr.take().unwrap());
        let url = stderr
            .lines()
            .map_while(Result::ok)
            .find_map(|l| {
                l.split_once("DevTools listening on ")
                    .map(|(_, u)| u.trim().to_string())
            })
            .expect("Chromium printed its DevTools address");
        let (ws, _) = tungstenite::connect(url.as_str()).unwrap();
        if let MaybeTlsStream::Plain(s) = ws.get_ref() {
            s.set_read_timeout(Some(Duration::from_secs(60))).unwrap();
        }
        let mut b = Browser {
            child,
            ws,
            session: String::new(),
            next_id: 0,
            events: Vec::new(),
            _profile: profile,
        };
        let targets = b.call("Target.getTargets", json!({}));
        let page = targets["targetInfos"]
            .as_array()
            .unwrap()
            .iter()
            .find(|t| t["type"] == "page")
            .expect("a page target")["targetId"]
            .clone();
        let s = b.call(
            "Target.attachToTarget",
            json!({"targetId": page, "flatten": true}),
        );
        b.session = s["sessionId"].as_str().unwrap().to_string();
        for m in ["Page.enable", "Runtime.enable", "Log.enable"] {
            b.call(m, json!({}));
        }
        b
    }

    /// Sends a command (to the page once attached) and returns its result.
    fn call(&mut self, method: &str, params: Value) -> Value {
        self.next_id += 1;
        let id = self.next_id;
        let mut msg = json!({"id": id, "method": method, "params": params});
        if !self.session.is_empty() {
            msg["sessionId"] = self.session.clone().into();
        }
        self.ws.send(Message::text(msg.to_string())).unwrap();
        loop {
            let v = self.read();
            if v["id"] == id {
                assert!(v.get("error").is_none(), "{method}: {v}");
                return v["result"].clone();
            }
            self.events.push(v);
        }
    }

    fn read(&mut self) -> Value {
        loop {
            if let Message::Text(t) = self.ws.read().unwrap() {
                return serde_json::from_str(&t).unwrap();
            }
        }
    }

    /// Waits for an event of `method`, among those already read or new ones.
    fn wait_event(&mut self, method: &str) -> Value {
        if let Some(i) = self.events.iter().position(|e| e["method"] == method) {
            return self.events.remove(i);
        }
        loop {
            let v = self.read();
            if v["method"] == method {
                return v;
            }
            self.events.push(v);
        }
    }

    /// The value of a JavaScript expression in the page.
    fn eval(&mut self, expr: &str) -> Value {
        let r = self.call(
            "Runtime.evaluate",
            json!({"expression": expr, "returnByValue": true}),
        );
        assert!(r.get("exceptionDetails").is_none(), "{expr}: {r}");
        r["result"]["value"].clone()
    }

    /// A left click at (x, y), as a user's mouse makes it.
    fn click(&mut self, x: f64, y: f64) {
        for kind in ["mousePressed", "mouseReleased"] {
            self.call(
                "Input.dispatchMouseEvent",
                json!({"type": kind, "x": x, "y": y, "button": "left", "clickCount": 1}),
            );
        }
    }

    /// The errors the page reported: exceptions, console.error, and the
    /// browser's log entries of level error.
    fn errors(&mut self) -> Vec<Value> {
        // A round trip, so every event sent before it has been read.
        self.eval("1");
        self.events
            .iter()
            .filter(|e| {
                e["method"] == "Runtime.exceptionThrown"
                    || (e["method"] == "Runtime.consoleAPICalled" && e["params"]["type"] == "error")
                    || (e["method"] == "Log.entryAdded" && e["params"]["entry"]["level"] == "error")
            })
            .cloned()
            .collect()
    }
}

/// The browser, or a printed reason to skip; under PHPUSH_REQUIRE_BROWSER=1
/// a missing browser fails the test.
fn browser() -> Option<Browser> {
    match chromium() {
        Some(b) => Some(Browser::start(b)),
        None if std::env::var("PHPUSH_REQUIRE_BROWSER").as_deref() == Ok("1") => {
            panic!("PHPUSH_REQUIRE_BROWSER=1 but no chromium is installed")
        }
        None => {
            eprintln!("skipped: no chromium installed (apt-get install chromium)");
            None
        }
    }
}

/// Share of a PNG's pixels that are not the most common colour, and how
/// many colours it has.
fn png_variety(bytes: &[u8]) -> (f64, usize) {
    let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
        .read_info()
        .unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    let px = info.color_type.samples();
    let mut counts = std::collections::HashMap::new();
    for p in buf[..info.buffer_size()].chunks(px) {
        *counts.entry(p.to_vec()).or_insert(0usize) += 1;
    }
    let total: usize = counts.values().sum();
    let top = counts.values().copied().max().unwrap_or(0);
    (1.0 - top as f64 / total as f64, counts.len())
}

#[test]
fn in_a_browser_the_page_loads_sorts_and_plays_a_plan() {
    let Some(mut b) = browser() else { return };
    let (data, _) = page_data();
    let url = format!(
        "file://{}",
        report()
            .join("report.html")
            .canonicalize()
            .unwrap()
            .display()
    );
    b.call("Page.navigate", json!({"url": url}));
    b.wait_event("Page.loadEventFired");
    assert_eq!(b.eval("document.body.dataset.ready"), "1");
    let errors = b.errors();
    assert!(errors.is_empty(), "the page reported errors: {errors:?}");
    let rows = data["rows"].as_array().unwrap().len();
    assert_eq!(
        b.eval("document.querySelectorAll('#summary tbody tr').length"),
        rows
    );
    let pairs = data["pairs"].as_array().unwrap();
    assert_eq!(
        b.eval("document.querySelectorAll('#grid .card').length"),
        pairs.len()
    );
    // Sorting by success puts the rows in its order, and a second click
    // turns it round.
    let success_col = data["columns"]
        .as_array()
        .unwrap()
        .iter()
        .position(|c| c == "success")
        .unwrap();
    let read_col = format!(
        "[...document.querySelectorAll('#summary tbody tr')].map(r => parseFloat(r.cells[{success_col}].textContent))"
    );
    let th = format!("document.querySelectorAll('#summary th')[{success_col}]");
    for descending in [false, true] {
        b.eval(&format!("{th}.click()"));
        let got: Vec<f64> = serde_json::from_value(b.eval(&read_col)).unwrap();
        let mut want = got.clone();
        want.sort_by(f64::total_cmp);
        if descending {
            want.reverse();
        }
        assert_eq!(got, want);
    }
    // The planner filter leaves that planner's rows and cards.
    b.eval("{ const s = document.querySelector('#f-planner'); s.value = 'ooa'; s.dispatchEvent(new Event('change')); }");
    assert_eq!(
        b.eval("document.querySelectorAll('#summary tbody tr').length"),
        3
    );
    let ooa = pairs.iter().filter(|p| p["planner"] == "ooa").count();
    assert_eq!(
        b.eval("document.querySelectorAll('#grid .card:not([hidden])').length"),
        ooa
    );
    b.eval("{ const s = document.querySelector('#f-planner'); s.value = ''; s.dispatchEvent(new Event('change')); }");
    // A click on the card of a plan of two or more executed actions opens
    // the viewer and plays it: frame 0 first, then later frames.
    let k = pairs
        .iter()
        .position(|p| {
            p["actions"]
                .as_array()
                .unwrap()
                .iter()
                .filter(|a| !a["state"].is_null())
                .count()
                >= 2
        })
        .expect("a plan of two actions");
    let at: Vec<f64> = serde_json::from_value(b.eval(&format!(
        "(() => {{ const c = document.querySelector('.card[data-i=\"{k}\"]'); c.scrollIntoView({{block: 'center'}}); \
         const r = c.getBoundingClientRect(); return [r.x + r.width / 2, r.y + r.height / 2]; }})()"
    )))
    .unwrap();
    b.click(at[0], at[1]);
    assert_eq!(b.eval("document.querySelector('#viewer').hidden"), false);
    assert_eq!(
        b.eval("document.querySelector('#viewer').dataset.i"),
        k.to_string()
    );
    assert_eq!(
        b.eval("document.querySelector('#viewer').dataset.playing"),
        "1"
    );
    let frame = |b: &mut Browser| -> u64 {
        b.eval("+document.querySelector('#viewer').dataset.frame")
            .as_u64()
            .unwrap()
    };
    let started = Instant::now();
    let mut seen = vec![frame(&mut b)];
    let mut arm_seen = false;
    while started.elapsed() < Duration::from_secs(15) && *seen.last().unwrap() < 2 {
        std::thread::sleep(Duration::from_millis(100));
        arm_seen |= b.eval("!!document.querySelector('#viewer circle.arm')") == true;
        let f = frame(&mut b);
        if seen.last() != Some(&f) {
            seen.push(f);
        }
    }
    assert_eq!(seen.get(..3), Some(&[0, 1, 2][..]), "the frames it showed");
    assert!(arm_seen, "the arm was drawn moving between frames");
    let shot = b.call("Page.captureScreenshot", json!({"format": "png"}));
    let png = data_encoding::BASE64
        .decode(shot["data"].as_str().unwrap().as_bytes())
        .unwrap();
    std::fs::write(report().join("screenshot.png"), &png).unwrap();
    // The README's picture of the page is this one:
    // `PHPUSH_SCREENSHOT=docs/report-page.png cargo test ... page::in_a_browser`.
    if let Ok(path) = std::env::var("PHPUSH_SCREENSHOT") {
        std::fs::write(path, &png).unwrap();
    }
    let (share, colours) = png_variety(&png);
    assert!(
        share > 0.05 && colours > 16,
        "the screenshot looks blank: {share:.3} of pixels off the main colour, {colours} colours"
    );
    let errors = b.errors();
    assert!(errors.is_empty(), "the page reported errors: {errors:?}");
}

/// How long a page takes to open in headless Chromium: the median of five
/// loads, from navigation to the end of the load event (the script has
/// drawn the table and the cards by then), and its size. Measures the page
/// PHPUSH_REPORT_PAGE names (BENCHMARKS.md: the README's main job's), or
/// this file's small one:
/// `PHPUSH_REPORT_PAGE=DIR/report.html cargo test --release --test
/// integration page::open_time -- --ignored --nocapture`.
#[test]
#[ignore = "a measurement, run by hand"]
fn open_time() {
    let page = std::env::var("PHPUSH_REPORT_PAGE")
        .map(PathBuf::from)
        .unwrap_or_else(|_| report().join("report.html"));
    let Some(mut b) = browser() else { return };
    let url = format!("file://{}", page.canonicalize().unwrap().display());
    let mut times = Vec::new();
    for _ in 0..5 {
        b.call("Page.navigate", json!({"url": url}));
        b.wait_event("Page.loadEventFired");
        let ms = b.eval("performance.getEntriesByType('navigation')[0].loadEventEnd");
        times.push(ms.as_f64().unwrap());
        b.events.clear();
    }
    times.sort_by(f64::total_cmp);
    let cards = b.eval("document.querySelectorAll('#grid .card').length");
    let bytes = std::fs::metadata(&page).unwrap().len();
    println!(
        "{}: {:.2} MB, {cards} cards, opens in {:.0} ms (median of 5; {:.0}–{:.0} ms)",
        page.display(),
        bytes as f64 / 1e6,
        times[2],
        times[0],
        times[4]
    );
    let errors = b.errors();
    assert!(errors.is_empty(), "the page reported errors: {errors:?}");
}
