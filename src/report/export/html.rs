//! The HTML page of a batch (`--html FILE`, `meshfix render`): one self-contained file
//! (no network access: no external script, style, font or image; pictures are `data:`
//! URIs, and a Content-Security-Policy forbids the browser any other request) that a
//! reviewer opens from a CI artifact store.
//!
//! The page: the summary (files, ok, failed, intersecting, embedded; the volumes where
//! signed and solid differ), then one row per FileReport with status, findings,
//! faces, pairs, signed and solid volume, for `flow` its iterations, stop reason and
//! the output's pairs and volumes (as written), time, and
//! the thumbnails (input; for `flow` input and output side by side). A failed file's
//! row carries its error message with the line or byte offset; a flowed file's row
//! opens on the flow's plots. The table sorts on any column header, filters by text
//! and status, and shows [`PAGE_ROWS`] rows at a time, so that a page of 20 000 files
//! stays usable. At most [`MAX_PICTURES`] thumbnails are embedded (in report order),
//! which bounds the file's size.
//!
//! Built from the report's JSON form ([`page`]), so that `meshfix render` makes the
//! same page from a report file (without thumbnails: a report does not hold them).
//! Deterministic: the same report gives the same bytes.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde_json::Value;

use super::Exporter;
use crate::error::{Error, Result};
use crate::io::write_atomic;
use crate::render::plot::{bars, chart, chart_marked, escape, Marker, Series};
use crate::render::{base64, Thumbnail};
use crate::report::findings::{percent, Thresholds};
use crate::report::{FileReport, Report};

/// Rows shown per page of the table.
pub const PAGE_ROWS: usize = 100;
/// The most thumbnails embedded in one page.
pub const MAX_PICTURES: usize = 4000;

/// The HTML page of a run, written once when the batch ends.
pub struct HtmlExporter {
    path: PathBuf,
}

impl HtmlExporter {
    /// The page in `path`.
    pub fn new(path: &Path) -> Self {
        HtmlExporter { path: path.to_path_buf() }
    }
}

impl Exporter for HtmlExporter {
    fn file_done(&mut self, _: &FileReport, _: &dyn Fn() -> Report) -> Result<()> {
        Ok(())
    }

    fn finish(&mut self, report: &Report) -> Result<()> {
        let json = serde_json::to_value(report)
            .map_err(|e| Error::io(&self.path, std::io::Error::other(e)))?;
        let pictures: Vec<&[Thumbnail]> =
            report.files.iter().map(|f| &f.thumbnails[..]).collect();
        let moved_far: Vec<Option<f64>> =
            report.files.iter().map(|f| f.moved_far).collect();
        let html = page_with(&json, &pictures, &moved_far);
        write_atomic(&self.path, |w| w.write_all(html.as_bytes()))
    }
}

fn num(v: &Value) -> Option<f64> {
    v.as_f64()
}

/// A count as an integer; any other value in 7 significant digits (scientific
/// outside `[1e-3, 1e7)`).
fn fmt_num(v: Option<f64>) -> String {
    match v {
        None => "—".into(),
        Some(x) if x == x.trunc() && x.abs() < 1e15 => format!("{x:.0}"),
        Some(x) if (1e-3..1e7).contains(&x.abs()) => {
            let digits = (6 - x.abs().log10().floor() as i32).clamp(0, 12) as usize;
            format!("{x:.digits$}")
        }
        Some(x) => format!("{x:.6e}"),
    }
}

/// A table cell sorted by `key` (a number, or text when `None`).
fn cell(out: &mut String, key: Option<f64>, text: &str, class: &str) {
    match key {
        Some(k) if k.is_finite() => {
            let _ = write!(out, "<td class=\"{class}\" data-v=\"{k}\">{text}</td>");
        }
        _ => {
            let _ = write!(out, "<td class=\"{class}\">{text}</td>");
        }
    }
}

/// The page of the report `report` (its JSON form); `pictures[i]` are the thumbnails
/// of `report.files[i]` (missing or empty: none).
pub fn page(report: &Value, pictures: &[&[Thumbnail]]) -> String {
    page_with(report, pictures, &[])
}

/// [`page`], with `moved_far[i]`, when given, the `MOVED_FAR` threshold of
/// `report.files[i]` (the report it was read from, for a merge by `meshfix render`);
/// else the report's `settings.moved_far`, else the default
/// ([`crate::report::findings::MOVED_FAR`]). An output farther than it is marked red.
pub fn page_with(
    report: &Value,
    pictures: &[&[Thumbnail]],
    moved_far: &[Option<f64>],
) -> String {
    let settings: std::collections::BTreeMap<String, Value> = report["settings"]
        .as_object()
        .map(|m| m.iter().map(|(k, v)| (k.clone(), v.clone())).collect())
        .unwrap_or_default();
    let default_far = Thresholds::of_settings(&settings).moved_far;
    let command = report["command"].as_str().unwrap_or("check");
    let flow = command == "flow";
    let files = report["files"].as_array().map_or(&[][..], |v| &v[..]);
    let summary = &report["summary"];
    let version = report["tool"]["version"].as_str().unwrap_or("");
    let mut h = String::with_capacity(4096 + files.len() * 600);
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; \
         img-src data:; style-src 'unsafe-inline'; script-src 'unsafe-inline'\">\n\
         <title>meshfix {command}: {} files</title>\n<style>{STYLE}</style>\n</head>\n<body>\n\
         <h1>meshfix {command}</h1>\n<p class=\"tool\">meshfix {}</p>\n",
        files.len(),
        escape(version)
    );
    // The summary.
    h.push_str("<section id=\"summary\"><dl>");
    for (key, label) in [
        ("files", "files"),
        ("ok", "ok"),
        ("failed", "failed"),
        ("intersecting", "self-intersecting"),
        ("embedded", "free of self-intersections"),
    ] {
        let v = summary[key].as_u64().map_or("—".into(), |n| n.to_string());
        let class = match key {
            "failed" | "intersecting" if summary[key].as_u64().unwrap_or(0) > 0 => {
                " class=\"bad\""
            }
            _ => "",
        };
        let _ = write!(h, "<div{class}><dt>{label}</dt><dd>{v}</dd></div>");
    }
    if let Some(t) = num(&summary["elapsed_s"]) {
        let _ = write!(h, "<div><dt>seconds</dt><dd>{t:.2}</dd></div>");
    }
    h.push_str("</dl>");
    let differing: Vec<String> = files
        .iter()
        .filter_map(|f| {
            let s = &f["input"];
            let (a, b) = (num(&s["signed_volume"])?, num(&s["solid_volume"])?);
            ((a - b).abs() > 1e-9 * a.abs().max(b.abs()).max(1e-300)).then(|| {
                format!(
                    "<li>{}: signed {} · solid {}</li>",
                    escape(f["path"].as_str().unwrap_or("")),
                    fmt_num(Some(a)),
                    fmt_num(Some(b))
                )
            })
        })
        .take(50)
        .collect();
    if !differing.is_empty() {
        h.push_str(
            "<details><summary>Signed and solid volume differ (overlaps counted twice, \
             inverted pockets subtracted)</summary><ul>",
        );
        h.push_str(&differing.concat());
        h.push_str("</ul></details>");
    }
    h.push_str("</section>\n");
    // The controls and the table.
    h.push_str(
        "<section id=\"table\"><div class=\"controls\">\
         <label>Filter <input id=\"filter\" type=\"search\" placeholder=\"path, code, message\"></label> \
         <label>Status <select id=\"status\"><option value=\"\">all</option>\
         <option value=\"failed\">failed</option><option value=\"intersecting\">self-intersecting</option>\
         <option value=\"findings\">with errors or warnings</option><option value=\"ok\">ok</option>\
         </select></label> \
         <button id=\"prev\" type=\"button\">‹ previous</button> <span id=\"pageinfo\"></span> \
         <button id=\"next\" type=\"button\">next ›</button></div>\n<table id=\"files\"><thead><tr>",
    );
    let mut headers = vec![
        ("file", "text"),
        ("status", "text"),
        ("findings", "text"),
        ("faces", "num"),
        ("pairs", "num"),
        ("signed volume", "num"),
        ("solid volume", "num"),
    ];
    if flow {
        headers.extend([
            ("iterations", "num"),
            ("stop", "text"),
            ("output pairs", "num"),
            ("output signed volume", "num"),
            ("output solid volume", "num"),
            ("moved % of diagonal", "num"),
            ("back exactly %", "num"),
        ]);
    }
    headers.extend([("seconds", "num"), ("pictures", "none")]);
    for (k, (name, kind)) in headers.iter().enumerate() {
        let _ = write!(h, "<th data-col=\"{k}\" data-type=\"{kind}\">{name}</th>");
    }
    h.push_str("</tr></thead>\n<tbody>\n");
    let mut budget = MAX_PICTURES;
    for (i, f) in files.iter().enumerate() {
        // Rows past the first page start hidden, so the browser lays out one page
        // before the script runs.
        let hidden = i >= PAGE_ROWS;
        let far = moved_far.get(i).copied().flatten().unwrap_or(default_far);
        row(
            &mut h,
            f,
            pictures.get(i).copied().unwrap_or(&[]),
            Shown { flow, hidden, moved_far: far },
            &mut budget,
        );
    }
    h.push_str("</tbody></table></section>\n");
    let _ = write!(
        h,
        "<script>const PAGE_ROWS = {PAGE_ROWS};\n{SCRIPT}</script>\n</body>\n</html>\n"
    );
    h
}

/// How one row is shown.
#[derive(Clone, Copy)]
struct Shown {
    /// A `flow` report's row (its columns).
    flow: bool,
    /// Past the first page.
    hidden: bool,
    /// The `MOVED_FAR` threshold the file's report was written with.
    moved_far: f64,
}

fn row(
    h: &mut String,
    f: &Value,
    pictures: &[Thumbnail],
    shown: Shown,
    budget: &mut usize,
) {
    let Shown { flow, hidden, moved_far } = shown;
    let path = f["path"].as_str().unwrap_or("");
    let status = f["status"].as_str().unwrap_or("");
    let input = &f["input"];
    let pairs = num(&input["self_intersections"]["pairs"]);
    let intersecting = pairs.is_some_and(|p| p > 0.0);
    let findings = f["findings"].as_array().map_or(&[][..], |v| &v[..]);
    let serious = findings
        .iter()
        .any(|x| matches!(x["severity"].as_str(), Some("error" | "warning")));
    let mut tags = vec![status];
    if intersecting {
        tags.push("intersecting");
    }
    if serious {
        tags.push("findings");
    }
    let class = if hidden { " class=\"hidden\"" } else { "" };
    let _ = write!(h, "<tr data-tags=\"{}\"{class}>", tags.join(" "));
    cell(h, None, &format!("<span class=\"path\">{}</span>", escape(path)), "");
    cell(h, None, &format!("<span class=\"st {status}\">{status}</span>"), "");
    let mut fl = String::new();
    for x in findings {
        let sev = x["severity"].as_str().unwrap_or("info");
        let _ = write!(
            fl,
            "<span class=\"f {sev}\" title=\"{}\">{}</span> ",
            escape(x["message"].as_str().unwrap_or("")),
            escape(x["code"].as_str().unwrap_or(""))
        );
    }
    if let Some(e) = f.get("error").filter(|e| !e.is_null()) {
        let mut at = String::new();
        if let Some(l) = e["line"].as_u64() {
            at = format!(" (line {l})");
        } else if let Some(o) = e["offset"].as_u64() {
            at = format!(" (byte {o})");
        }
        let _ = write!(
            fl,
            "<div class=\"err\">{}{}: {}</div>",
            escape(e["kind"].as_str().unwrap_or("")),
            at,
            escape(e["message"].as_str().unwrap_or(""))
        );
    }
    if let Some(e) = f.get("export_error").filter(|e| !e.is_null()) {
        let _ = write!(
            fl,
            "<div class=\"err\">export: {}</div>",
            escape(e["message"].as_str().unwrap_or(""))
        );
    }
    cell(h, None, &fl, "");
    let faces = num(&input["faces"]);
    cell(h, faces, &fmt_num(faces), "n");
    cell(h, pairs, &fmt_num(pairs), if intersecting { "n bad" } else { "n" });
    volumes(h, input);
    if flow {
        let fs = &f["flow"];
        let it = num(&fs["iterations"]);
        cell(h, it, &fmt_num(it), "n");
        let stop = fs["stop_reason"].as_str().unwrap_or("");
        let mut stop_cell = escape(stop);
        if let Some(history) = fs["history"].as_array().filter(|v| !v.is_empty()) {
            let _ = write!(
                stop_cell,
                "<details><summary>plots</summary>{}</details>",
                plots(f, history, stop)
            );
        }
        cell(h, None, &stop_cell, "");
        let output = &f["output"];
        let out_pairs = num(&output["self_intersections"]["pairs"]);
        let bad = out_pairs.is_some_and(|p| p > 0.0);
        cell(h, out_pairs, &fmt_num(out_pairs), if bad { "n bad" } else { "n" });
        // The output's volumes as written (re-read from disk): the flow rescales to
        // the input's area, not its volume, so these are what it changed.
        volumes(h, output);
        // How far the written mesh lies from the input (Hausdorff over the input's
        // bounding-box diagonal): what a repair is judged by besides its pairs.
        // Red above the threshold the report was written with (`--moved-far`), as
        // its MOVED_FAR finding.
        let moved = num(&output["moved"]["relative"]);
        let far = moved.is_some_and(|m| m > moved_far);
        let text = moved.map_or("—".into(), |m| format!("{:.2}", 100.0 * m));
        let text = if far {
            format!(
                "<span title=\"more than {} % (--moved-far)\">{text}</span>",
                percent(moved_far)
            )
        } else {
            text
        };
        cell(h, moved, &text, if far { "n bad" } else { "n" });
        // The share of the output's vertices at their input coordinates exactly.
        let back = num(&output["moved"]["returned"]);
        let text = back.map_or("—".into(), |b| format!("{:.1}", 100.0 * b));
        cell(h, back, &text, "n");
    }
    let secs = num(&f["elapsed_s"]);
    cell(h, secs, &secs.map_or("—".into(), |s| format!("{s:.3}")), "n");
    let mut pics = String::new();
    for p in pictures {
        if *budget == 0 {
            break;
        }
        *budget -= 1;
        let _ = write!(
            pics,
            "<figure><img alt=\"{} of {}\" width=\"{s}\" height=\"{s}\" loading=\"lazy\" \
             src=\"data:image/png;base64,{}\"><figcaption>{}</figcaption></figure>",
            p.label,
            escape(path),
            base64(&p.png),
            p.label,
            s = crate::render::THUMBNAIL_SIZE
        );
    }
    if !pics.is_empty() {
        // A wrapping row: the output goes below the input when the column is narrow.
        pics = format!("<div class=\"thumbs\">{pics}</div>");
    }
    cell(h, None, &pics, "pics");
    h.push_str("</tr>\n");
}

/// The signed and solid volume cells of mesh statistics `stats` (an input's or an
/// output's), the solid volume's note as the tooltip of a missing one.
fn volumes(h: &mut String, stats: &Value) {
    let signed = num(&stats["signed_volume"]);
    cell(h, signed, &fmt_num(signed), "n");
    let solid = num(&stats["solid_volume"]);
    let solid_text = match (solid, stats["solid_volume_note"].as_str()) {
        (None, Some(note)) => format!("<span title=\"{}\">—</span>", escape(note)),
        _ => fmt_num(solid),
    };
    cell(h, solid, &solid_text, "n");
}

/// The length of the diagonal of the bounding box in mesh statistics `stats`.
fn bbox_diagonal(stats: &Value) -> Option<f64> {
    let corner = |k: &str| -> Option<[f64; 3]> {
        let c = stats["bbox"][k].as_array()?;
        Some([num(c.first()?)?, num(c.get(1)?)?, num(c.get(2)?)?])
    };
    let (lo, hi) = (corner("min")?, corner("max")?);
    let d = (0..3).map(|k| (hi[k] - lo[k]) * (hi[k] - lo[k])).sum::<f64>().sqrt();
    d.is_finite().then_some(d)
}

/// The flow's charts of what it changes: the signed volume per iteration, the
/// intersecting steps marked; how far the vertices moved per iteration (`moved`, the
/// largest vertex displacement in % of the input's diagonal), with the re-inflated
/// mesh's (`flow.reinflation.moved`) as a last marker when `--reinflate` ran; and the
/// bounding-box diagonal of the input against the output as written. Not the area:
/// each iterate is rescaled to the input's area (cMCF's normalization to unit area,
/// mapped back to the input's frame), so its plot was a flat line.
fn plots(f: &Value, history: &[Value], stop: &str) -> String {
    let it = |e: &Value| num(&e["iteration"]).unwrap_or(f64::NAN);
    let series = |key: &str, name: &'static str| Series {
        name,
        points: history.iter().filter_map(|e| Some((it(e), num(&e[key])?))).collect(),
    };
    let flags: Vec<Option<bool>> =
        history.iter().map(|e| e["intersecting"].as_bool()).collect();
    let mut s = String::from("<div class=\"plots\">");
    s.push_str(&chart(&series("signed_volume", "signed volume"), &flags, stop));
    let mut moved = series("moved", MOVED_SERIES);
    for p in &mut moved.points {
        p.1 *= 100.0;
    }
    if !moved.points.is_empty() {
        // Re-inflation starts from the last iterate: its result is one step further.
        let reinflated = num(&f["flow"]["reinflation"]["moved"]).map(|m| Marker {
            label: "re-inflated",
            point: (moved.points.last().map_or(0.0, |p| p.0) + 1.0, 100.0 * m),
        });
        s.push_str(&chart_marked(&moved, &flags, stop, reinflated.as_ref()));
    }
    let diagonals: Vec<(&str, f64)> = [("input", &f["input"]), ("output", &f["output"])]
        .into_iter()
        .filter_map(|(label, stats)| Some((label, bbox_diagonal(stats)?)))
        .collect();
    if !diagonals.is_empty() {
        s.push_str(&bars("bounding-box diagonal", &diagonals));
    }
    if flags.iter().any(|f| f.is_some()) {
        let tracked = Series {
            name: "intersecting (1) or not (0)",
            points: history
                .iter()
                .filter_map(|e| {
                    Some((it(e), f64::from(u8::from(e["intersecting"].as_bool()?))))
                })
                .collect(),
        };
        s.push_str(&chart(&tracked, &flags, stop));
    }
    s.push_str("</div>");
    s
}

/// The name of the chart of `flow.history[].moved`.
pub const MOVED_SERIES: &str = "largest move, % of diagonal";

const STYLE: &str = "\
body{font:14px/1.4 system-ui,-apple-system,'Segoe UI',sans-serif;margin:1em;color:#222}\
h1{font-size:1.4em;margin:0}.tool{color:#666;margin:.2em 0 1em}\
#summary dl{display:flex;flex-wrap:wrap;gap:1em;margin:0 0 1em}\
#summary dl div{border:1px solid #ddd;border-radius:6px;padding:.4em .9em;min-width:6em}\
#summary dt{color:#666;font-size:.85em}#summary dd{margin:0;font-size:1.5em;font-weight:600}\
#summary .bad dd{color:#c00}\
.controls{margin:.5em 0;display:flex;gap:.6em;align-items:center;flex-wrap:wrap}\
table{border-collapse:collapse;width:100%}\
th{position:sticky;top:0;background:#f4f4f4;cursor:pointer;text-align:left;padding:.3em .35em;border-bottom:2px solid #ccc;vertical-align:bottom}\
th[data-type=none]{cursor:default}th.asc::after{content:' ▲'}th.desc::after{content:' ▼'}\
td{padding:.3em .35em;border-bottom:1px solid #eee;vertical-align:top}\
td.n{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}td.bad{color:#c00;font-weight:600}\
.path{font-family:ui-monospace,monospace;word-break:break-all;display:inline-block;min-width:7em;max-width:22em}\
.thumbs{display:flex;flex-wrap:wrap;gap:.3em}\
.st{padding:0 .4em;border-radius:3px}.st.ok{background:#e6f4ea}.st.failed{background:#fde8e8;color:#a00}\
.f{display:inline-block;font:11px ui-monospace,monospace;border-radius:3px;padding:0 .3em;margin:1px}\
.f.error{background:#fde8e8;color:#a00}.f.warning{background:#fff4d6;color:#8a5a00}.f.info{background:#eef;color:#446}\
.err{color:#a00;font-family:ui-monospace,monospace;font-size:12px;margin-top:.3em}\
figure{margin:0;text-align:center}figcaption{font-size:11px;color:#666}\
img{border:1px solid #ddd;width:120px;height:120px}.plots svg{display:block;margin:.3em 0}\
tr.hidden{display:none}";

const SCRIPT: &str = r#"(function () {
  var body = document.querySelector('#files tbody');
  var rows = Array.prototype.slice.call(body.rows);
  var shown = rows;
  var page = 0;
  var filter = document.getElementById('filter');
  var status = document.getElementById('status');
  var info = document.getElementById('pageinfo');
  function apply() {
    var q = filter.value.toLowerCase();
    var s = status.value;
    shown = rows.filter(function (r) {
      if (s && (' ' + r.getAttribute('data-tags') + ' ').indexOf(' ' + s + ' ') < 0) return false;
      return !q || r.textContent.toLowerCase().indexOf(q) >= 0;
    });
    var pages = Math.max(1, Math.ceil(shown.length / PAGE_ROWS));
    if (page >= pages) page = pages - 1;
    var on = new Set(shown.slice(page * PAGE_ROWS, (page + 1) * PAGE_ROWS));
    rows.forEach(function (r) {
      var hide = !on.has(r);
      if (r.classList.contains('hidden') !== hide) r.classList.toggle('hidden', hide);
    });
    info.textContent = shown.length + ' of ' + rows.length + ' rows, page ' + (page + 1) + ' of ' + pages;
  }
  function key(r, c, type) {
    var td = r.cells[c];
    if (type === 'num') {
      var v = td.getAttribute('data-v');
      return v === null ? -Infinity : parseFloat(v);
    }
    return td.textContent.toLowerCase();
  }
  document.querySelectorAll('#files th').forEach(function (th) {
    var type = th.getAttribute('data-type');
    if (type === 'none') return;
    th.addEventListener('click', function () {
      var c = parseInt(th.getAttribute('data-col'), 10);
      var desc = th.classList.contains('asc');
      document.querySelectorAll('#files th').forEach(function (o) { o.classList.remove('asc', 'desc'); });
      th.classList.add(desc ? 'desc' : 'asc');
      var keyed = rows.map(function (r, i) { return [key(r, c, type), i, r]; });
      keyed.sort(function (a, b) {
        var d = a[0] < b[0] ? -1 : a[0] > b[0] ? 1 : a[1] - b[1];
        return desc ? -d : d;
      });
      rows = keyed.map(function (k) { return k[2]; });
      rows.forEach(function (r) { body.appendChild(r); });
      apply();
    });
  });
  // The filter lives in the address too (`page.html#status=intersecting&q=cow`), so a
  // filtered view can be linked.
  function save() {
    var parts = [];
    if (status.value) parts.push('status=' + encodeURIComponent(status.value));
    if (filter.value) parts.push('q=' + encodeURIComponent(filter.value));
    history.replaceState(null, '', parts.length ? '#' + parts.join('&') : location.pathname);
  }
  location.hash.replace(/^#/, '').split('&').forEach(function (kv) {
    var i = kv.indexOf('=');
    if (i < 0) return;
    var k = kv.slice(0, i), v = decodeURIComponent(kv.slice(i + 1));
    if (k === 'status') status.value = v;
    if (k === 'q') filter.value = v;
  });
  filter.addEventListener('input', function () { page = 0; save(); apply(); });
  status.addEventListener('change', function () { page = 0; save(); apply(); });
  document.getElementById('prev').addEventListener('click', function () { if (page > 0) { page--; apply(); } });
  document.getElementById('next').addEventListener('click', function () { page++; apply(); });
  apply();
})();
"#;

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn every_file_has_a_row_and_text_is_escaped() {
        let report = json!({
            "command": "check",
            "tool": {"version": "0.1"},
            "summary": {"files": 2, "ok": 1, "failed": 1, "intersecting": 1, "embedded": 0},
            "files": [
                {"path": "a<b>.obj", "status": "ok", "findings": [
                    {"code": "SELF_INTERSECTION", "severity": "error", "count": 3, "message": "3 pairs"}],
                 "input": {"faces": 12, "signed_volume": 1.0, "solid_volume": 0.5,
                           "self_intersections": {"pairs": 3}}},
                {"path": "bad.off", "status": "failed", "findings": [],
                 "error": {"kind": "parse", "message": "bad.off: line 3: a face", "line": 3}}
            ]
        });
        let png = Thumbnail { label: "input", png: vec![1, 2, 3] };
        let pics: Vec<&[Thumbnail]> = vec![std::slice::from_ref(&png), &[]];
        let html = page(&report, &pics);
        assert!(html.starts_with("<!DOCTYPE html>"));
        assert_eq!(html.matches("<tr data-tags=").count(), 2);
        assert!(html.contains("a&lt;b&gt;.obj") && !html.contains("a<b>.obj"));
        assert!(html.contains("parse (line 3): bad.off: line 3: a face"));
        assert!(html.contains("data:image/png;base64,AQID"));
        assert!(html.contains("data-tags=\"ok intersecting findings\""));
        assert!(
            !html.contains("http://")
                || html.matches("http://").count()
                    == html.matches("xmlns=\"http://www.w3.org/2000/svg\"").count()
        );
        assert_eq!(page(&report, &pics), html, "deterministic");
    }

    #[test]
    fn a_flow_row_shows_the_outputs_volumes_and_plots_what_changes() {
        let history = json!([
            {"iteration": 0, "intersecting": true, "area": 6.0, "signed_volume": 0.75},
            {"iteration": 1, "intersecting": true, "area": 6.0, "signed_volume": 0.5},
            {"iteration": 2, "intersecting": false, "area": 6.0, "signed_volume": 0.375}
        ]);
        let report = json!({
            "command": "flow",
            "tool": {"version": "0.1"},
            "summary": {"files": 1, "ok": 1, "failed": 0, "intersecting": 0, "embedded": 1},
            "files": [{
                "path": "dented.obj", "status": "ok", "findings": [],
                "input": {"faces": 12, "signed_volume": 0.75, "solid_volume": 0.625,
                          "self_intersections": {"pairs": 3},
                          "bbox": {"min": [0.0, 0.0, 0.0], "max": [1.0, 2.0, 2.0]}},
                "flow": {"iterations": 2, "stop_reason": "embedded", "history": history},
                "output": {"faces": 12, "signed_volume": 0.375, "solid_volume": 0.3125,
                           "self_intersections": {"pairs": 0},
                           "bbox": {"min": [0.0, 0.0, 0.0], "max": [0.0, 0.0, 1.5]},
                           "moved": {"hausdorff": 0.75, "relative": 0.25}}
            }]
        });
        let html = page(&report, &[]);
        for header in [
            "output pairs",
            "output signed volume",
            "output solid volume",
            "moved % of diagonal",
        ] {
            assert!(html.contains(&format!("num\">{header}</th>")), "{header}");
        }
        // The input's volumes, then the output's, as written.
        let row = &html[html.find("<tr data-tags=").unwrap()..];
        let (i, o) =
            (row.find("data-v=\"0.625\"").unwrap(), row.find("data-v=\"0.3125\""));
        assert!(i < o.expect("the output's solid volume"));
        assert!(row.contains("data-v=\"0.375\""), "the output's signed volume");
        assert!(row.contains("data-v=\"0.25\"") && row.contains(">25.00<"), "moved");
        // The area is the input's at every step: no plot of it; the volume and the
        // bounding-box diagonals (3 against 1.5) instead.
        assert!(!html.contains("<title>area</title>"), "no area plot");
        assert!(html.contains("<title>signed volume</title>"));
        assert!(html.contains("<title>bounding-box diagonal</title>"));
        assert!(html.contains(">3.0000<") && html.contains(">1.5000<"), "diagonals");
        // Both thumbnails in one wrapping row.
        let pngs = [
            Thumbnail { label: "input", png: vec![1] },
            Thumbnail { label: "output", png: vec![2] },
        ];
        let html = page(&report, &[&pngs[..]]);
        let thumbs = &html[html.find("<div class=\"thumbs\">").expect("wrapping row")..];
        assert!(
            thumbs.find("alt=\"input of").unwrap()
                < thumbs.find("alt=\"output of").unwrap()
        );
        assert!(STYLE.contains(".thumbs{display:flex;flex-wrap:wrap"));
    }

    /// A flow report with `moved` per step, the output 3 % of the diagonal away with
    /// `returned` 0.25, re-inflated when `reinflated` is given, and `settings`.
    fn moved_report(reinflated: Option<f64>, settings: Value) -> Value {
        let mut flow = json!({"iterations": 2, "stop_reason": "embedded", "history": [
            {"iteration": 0, "intersecting": true, "signed_volume": 0.75, "moved": 0.0},
            {"iteration": 1, "intersecting": true, "signed_volume": 0.5, "moved": 0.02},
            {"iteration": 2, "intersecting": false, "signed_volume": 0.375, "moved": 0.04}
        ]});
        if let Some(m) = reinflated {
            flow["reinflation"] = json!({"target": "local", "region": 10, "steps": 3,
                "rounds": 2, "tests": 5, "returned": 90, "vertices": 100, "moved": m});
        }
        json!({
            "command": "flow",
            "tool": {"version": "0.1"},
            "settings": settings,
            "summary": {"files": 1, "ok": 1, "failed": 0, "intersecting": 0, "embedded": 1},
            "files": [{
                "path": "dented.obj", "status": "ok", "findings": [],
                "input": {"faces": 12, "self_intersections": {"pairs": 3}},
                "flow": flow,
                "output": {"faces": 12, "self_intersections": {"pairs": 0},
                           "moved": {"hausdorff": 0.09, "relative": 0.03, "returned": 0.25}}
            }]
        })
    }

    /// The cell of the `k`-th header named `header` in the page's first row.
    fn cell_of<'a>(html: &'a str, header: &str) -> &'a str {
        let heads = &html[..html.find("</thead>").unwrap()];
        let col = heads
            .split("<th ")
            .skip(1)
            .position(|t| t.contains(&format!(">{header}</th>")))
            .unwrap_or_else(|| panic!("no column {header}"));
        let row = &html[html.find("<tr data-tags=").unwrap()..];
        row.split("<td").nth(col + 1).unwrap().split("</td>").next().unwrap()
    }

    #[test]
    fn the_flow_plots_show_the_moves_and_the_reinflated_mesh() {
        let html = page(&moved_report(None, json!({})), &[]);
        let title = format!("<title>{MOVED_SERIES}</title>");
        assert!(html.contains(&title), "the moved chart");
        // In % of the diagonal: 0 → 4.
        assert!(html.contains("0.0000 → 4.0000"), "moved in %");
        assert!(!html.contains("re-inflated"), "no re-inflation: no marker");
        // The share back exactly, as a percentage.
        let back = cell_of(&html, "back exactly %");
        assert!(back.contains("data-v=\"0.25\"") && back.ends_with(">25.0"), "{back}");
        let html = page(&moved_report(Some(0.005), json!({})), &[]);
        let chart = html.split(&title).nth(1).unwrap().split("</svg>").next().unwrap();
        assert!(chart.contains(">re-inflated</text>"), "{chart}");
        assert!(chart.contains("<title>re-inflated: 5.0000e-1</title>"), "{chart}");
        assert!(chart.contains("0.0000 → 4.0000 → 5.0000e-1"), "{chart}");
    }

    #[test]
    fn moved_far_marks_red_by_the_reports_threshold() {
        let moved = |html: &str| cell_of(html, "moved % of diagonal").to_string();
        // 3 % against the default 2 % (no settings, or settings without the key).
        for settings in [json!(null), json!({"until_embedded": true})] {
            let html = page(&moved_report(None, settings), &[]);
            assert!(moved(&html).contains("n bad"), "{}", moved(&html));
            assert!(moved(&html).contains("more than 2 %"), "{}", moved(&html));
        }
        // Recorded 5 %: not red; recorded 1 %: red, and the title says so.
        let html = page(&moved_report(None, json!({"moved_far": 0.05})), &[]);
        assert!(!moved(&html).contains("bad"), "{}", moved(&html));
        let html = page(&moved_report(None, json!({"moved_far": 0.01})), &[]);
        assert!(moved(&html).contains("n bad") && moved(&html).contains("more than 1 %"));
        // A file's own threshold (a merged report's) wins over the settings'.
        let html = page_with(
            &moved_report(None, json!({"moved_far": 0.01})),
            &[],
            &[Some(0.05)],
        );
        assert!(!moved(&html).contains("bad"), "{}", moved(&html));
        let html =
            page_with(&moved_report(None, json!({"moved_far": 0.05})), &[], &[None]);
        assert!(!moved(&html).contains("bad"), "{}", moved(&html));
    }
}
