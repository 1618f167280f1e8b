//! The flow's plots as inline SVG: one small chart per quantity of the report's
//! `flow.history` (the signed volume; whether the mesh still intersects, as a band),
//! against the iteration, with the stop reason written at the last step; and bars
//! comparing one quantity of the input and the output ([`bars`]).
//!
//! Every text stays inside the picture: the chart's caption takes two lines of at
//! most [`CAPTION_CHARS`] characters each, which fit its width at the font size
//! used (a digit of a sans-serif font at 10 px is at most 6 px wide).

use std::fmt::Write;

/// One series: its name and `(iteration, value)` points.
pub struct Series<'a> {
    /// Shown above the chart.
    pub name: &'a str,
    /// The points, in iteration order; non-finite values are skipped.
    pub points: Vec<(f64, f64)>,
}

const W: f64 = 230.0;
const H: f64 = 90.0;
const PAD: f64 = 6.0;
/// The height below the plot area: two caption lines.
const FOOT: f64 = 30.0;
/// The most characters of one caption line: `(W − 2·PAD) / 6 px`.
pub const CAPTION_CHARS: usize = 36;

/// One point drawn apart from a chart's line, after it: the state a later phase
/// left (the re-inflated mesh after the flow's iterates), with its label beside it.
pub struct Marker<'a> {
    /// Written beside the point and in the caption (`re-inflated`).
    pub label: &'a str,
    /// Where it is drawn: `(x, y)` in the series' units.
    pub point: (f64, f64),
}

/// An SVG chart of `series` (a line with its first and last values labelled), the
/// iterations where the mesh was still intersecting as a red band along the bottom
/// (`intersecting[k]` for the k-th point, when tracked), and `stop` at the end.
pub fn chart(series: &Series<'_>, intersecting: &[Option<bool>], stop: &str) -> String {
    chart_marked(series, intersecting, stop, None)
}

/// [`chart`] with `marker`, when given and finite, drawn after the line's last point
/// (a dashed segment to an orange diamond, its label beside it, its value last in
/// the caption: `first → last → marker`).
pub fn chart_marked(
    series: &Series<'_>,
    intersecting: &[Option<bool>],
    stop: &str,
    marker: Option<&Marker<'_>>,
) -> String {
    let pts: Vec<(f64, f64)> = series
        .points
        .iter()
        .copied()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    let marker = marker.filter(|m| m.point.0.is_finite() && m.point.1.is_finite());
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{W}\" height=\"{}\" \
         viewBox=\"0 0 {W} {}\" role=\"img\"><title>{}</title>",
        18.0 + H + FOOT,
        18.0 + H + FOOT,
        escape(series.name)
    );
    let _ = write!(
        s,
        "<text x=\"{PAD}\" y=\"12\" font-size=\"11\">{}</text>",
        escape(series.name)
    );
    let top = 18.0;
    let _ = write!(
        s,
        "<rect x=\"0.5\" y=\"{top}\" width=\"{}\" height=\"{H}\" fill=\"none\" stroke=\"#ccc\"/>",
        W - 1.0
    );
    if pts.is_empty() {
        s.push_str("</svg>");
        return s;
    }
    let all = || pts.iter().chain(marker.map(|m| &m.point));
    let (x0, x1) = all()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let (y0, y1) = all()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.1), b.max(p.1)));
    let sx = |x: f64| {
        PAD + if x1 > x0 {
            (x - x0) / (x1 - x0) * (W - 2.0 * PAD)
        } else {
            0.5 * (W - 2.0 * PAD)
        }
    };
    let sy = |y: f64| {
        top + PAD
            + if y1 > y0 {
                (y1 - y) / (y1 - y0) * (H - 2.0 * PAD)
            } else {
                0.5 * (H - 2.0 * PAD)
            }
    };
    for (k, flag) in intersecting.iter().enumerate().take(pts.len()) {
        if *flag == Some(true) {
            let x = sx(pts[k].0);
            let _ = write!(
                s,
                "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"3\" height=\"4\" fill=\"#e61e1e\"/>",
                x - 1.5,
                top + H - 5.0
            );
        }
    }
    s.push_str(
        "<polyline fill=\"none\" stroke=\"#2b6cb0\" stroke-width=\"1.5\" points=\"",
    );
    for (x, y) in &pts {
        let _ = write!(s, "{:.1},{:.1} ", sx(*x), sy(*y));
    }
    s.push_str("\"/>");
    let (first, last) = (pts[0], pts[pts.len() - 1]);
    let mut values = format!("{} → {}", short(first.1), short(last.1));
    if let Some(m) = marker {
        let (x, y) = (sx(m.point.0), sy(m.point.1));
        // The label above the point, or below it when the point is at the top; its
        // right end at the point, so it stays inside the picture.
        let label_y = if y - 6.0 > top + 10.0 { y - 6.0 } else { y + 14.0 };
        let _ = write!(
            s,
            "<line x1=\"{:.1}\" y1=\"{:.1}\" x2=\"{x:.1}\" y2=\"{y:.1}\" stroke=\"#dd6b20\" \
             stroke-width=\"1\" stroke-dasharray=\"3 2\"/>\
             <path d=\"M{x:.1} {:.1}l4 4l-4 4l-4 -4z\" fill=\"#dd6b20\"><title>{}: {}</title></path>\
             <text x=\"{:.1}\" y=\"{label_y:.1}\" font-size=\"10\" text-anchor=\"end\" \
             fill=\"#dd6b20\">{}</text>",
            sx(last.0),
            sy(last.1),
            y - 4.0,
            escape(m.label),
            short(m.point.1),
            x.max(PAD + 6.0 * m.label.chars().count() as f64),
            escape(m.label),
        );
        values = fit(&format!("{values} → {}", short(m.point.1)));
    }
    let steps = fit(&format!("after {} steps, {stop}", last.0));
    let _ = write!(
        s,
        "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"3\" fill=\"#2b6cb0\"/>\
         <text x=\"{PAD}\" y=\"{}\" font-size=\"10\">{}</text>\
         <text x=\"{PAD}\" y=\"{}\" font-size=\"10\">{}</text></svg>",
        sx(last.0),
        sy(last.1),
        top + H + 12.0,
        escape(&values),
        top + H + 25.0,
        escape(&steps),
    );
    s
}

/// An SVG of one horizontal bar per `(label, value)`, scaled to the largest, each
/// with its value written: the input against the output of one quantity (the
/// bounding-box diagonal). Non-finite or negative values are left out.
pub fn bars(name: &str, bars: &[(&str, f64)]) -> String {
    const ROW: f64 = 22.0;
    const LABEL: f64 = 52.0;
    let shown: Vec<(&str, f64)> =
        bars.iter().copied().filter(|(_, v)| v.is_finite() && *v >= 0.0).collect();
    let height = 18.0 + ROW * shown.len() as f64 + PAD;
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{W}\" height=\"{height}\" \
         viewBox=\"0 0 {W} {height}\" role=\"img\"><title>{}</title>\
         <text x=\"{PAD}\" y=\"12\" font-size=\"11\">{}</text>",
        escape(name),
        escape(name)
    );
    let max = shown.iter().map(|b| b.1).fold(0.0, f64::max);
    // Room on the right for the value (`short` writes at most 12 characters).
    let span = W - LABEL - PAD - 74.0;
    for (k, (label, v)) in shown.iter().enumerate() {
        let y = 18.0 + ROW * k as f64;
        let len = if max > 0.0 { v / max * span } else { 0.0 };
        let _ = write!(
            s,
            "<text x=\"{PAD}\" y=\"{:.1}\" font-size=\"10\">{}</text>\
             <rect x=\"{LABEL}\" y=\"{:.1}\" width=\"{len:.1}\" height=\"12\" fill=\"#2b6cb0\"/>\
             <text x=\"{:.1}\" y=\"{:.1}\" font-size=\"10\">{}</text>",
            y + 10.0,
            escape(label),
            y + 1.0,
            LABEL + len + 4.0,
            y + 10.0,
            short(*v)
        );
    }
    s.push_str("</svg>");
    s
}

/// `text` cut to [`CAPTION_CHARS`] characters (an ellipsis marks the cut).
fn fit(text: &str) -> String {
    if text.chars().count() <= CAPTION_CHARS {
        return text.to_string();
    }
    let mut t: String = text.chars().take(CAPTION_CHARS - 1).collect();
    t.push('…');
    t
}

/// A number in 4 significant digits.
fn short(v: f64) -> String {
    format!("{v:.4e}").replace("e0", "")
}

/// Text for an HTML or SVG text node or attribute.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_chart_draws_its_points_and_marks_intersecting_steps() {
        let s = Series {
            name: "area <m²>",
            points: vec![(0.0, 2.0), (1.0, 1.5), (2.0, 1.25)],
        };
        let svg = chart(&s, &[Some(true), Some(true), Some(false)], "embedded");
        assert!(svg.starts_with("<svg") && svg.ends_with("</svg>"));
        assert!(svg.contains("area &lt;m²&gt;"));
        assert_eq!(svg.matches("fill=\"#e61e1e\"").count(), 2);
        assert!(svg.matches(",").count() >= 3);
        assert!(svg.contains("after 2 steps, embedded"));
        let empty = chart(&Series { name: "x", points: vec![] }, &[], "");
        assert!(empty.ends_with("</svg>"));
    }

    /// The text nodes of `svg` and the `y` of each.
    fn texts(svg: &str) -> Vec<(f64, String)> {
        svg.split("<text ")
            .skip(1)
            .map(|t| {
                let y = t.split("y=\"").nth(1).and_then(|r| r.split('"').next());
                let body = t.split('>').nth(1).and_then(|r| r.split('<').next());
                (y.unwrap().parse().unwrap(), body.unwrap().to_string())
            })
            .collect()
    }

    /// The height of `svg`'s viewBox.
    fn view_height(svg: &str) -> f64 {
        let v = svg.split("viewBox=\"").nth(1).unwrap().split('"').next().unwrap();
        v.split(' ').nth(3).unwrap().parse().unwrap()
    }

    #[test]
    fn captions_stay_inside_the_picture() {
        // The longest caption: 300 steps of a value of full width, between components.
        let s = Series {
            name: "signed volume",
            points: (0..=300)
                .map(|i| (f64::from(i), -1.234_567e-300 * f64::from(i)))
                .collect(),
        };
        let svg = chart(&s, &[], "between_components");
        let height = view_height(&svg);
        for (y, text) in texts(&svg) {
            assert!(y + 3.0 <= height, "{text} at y = {y} below {height}");
            let room = ((W - 2.0 * PAD) / 6.0) as usize;
            assert!(text.chars().count() <= room, "{text}: wider than {W} px");
        }
        assert!(svg.contains("after 300 steps, between_components"));
        let b = bars("bounding-box diagonal", &[("input", 2.5e37), ("output", 1.0)]);
        let height = view_height(&b);
        assert_eq!(b.matches("<rect").count(), 2);
        for (y, text) in texts(&b) {
            assert!(y + 3.0 <= height, "{text} at y = {y} below {height}");
        }
        assert!(b.contains(">2.5000e37<") && b.contains(">input<"));
    }

    #[test]
    fn a_marker_is_drawn_after_the_line_and_labelled() {
        let s =
            Series { name: "moved % of diagonal", points: vec![(0.0, 0.0), (4.0, 3.0)] };
        let m = Marker { label: "re-inflated", point: (5.0, 0.5) };
        let svg = chart_marked(&s, &[], "embedded", Some(&m));
        assert!(svg.contains(">re-inflated</text>"), "{svg}");
        assert!(svg.contains("<title>re-inflated: 5.0000e-1</title>"), "{svg}");
        assert!(svg.contains("stroke-dasharray"));
        assert!(svg.contains("0.0000 → 3.0000 → 5.0000e-1"), "{svg}");
        let height = view_height(&svg);
        for (y, text) in texts(&svg) {
            assert!(y + 3.0 <= height && y >= 10.0, "{text} at y = {y}");
        }
        // The marker's point is inside the plot: the x range reaches it.
        let d = svg.split("<path d=\"M").nth(1).unwrap();
        let x: f64 = d.split(' ').next().unwrap().parse().unwrap();
        assert!((x - (W - PAD)).abs() < 0.11, "{x}");
        // No marker, or a non-finite one: the plain chart.
        assert_eq!(chart_marked(&s, &[], "embedded", None), chart(&s, &[], "embedded"));
        let nan = Marker { label: "re-inflated", point: (5.0, f64::NAN) };
        assert_eq!(
            chart_marked(&s, &[], "embedded", Some(&nan)),
            chart(&s, &[], "embedded")
        );
    }
}
