//! The flow's plots as inline SVG: one small chart per quantity of the report's
//! `flow.history` (area, signed volume; whether the mesh still intersects, as a
//! band), against the iteration, with the stop reason written at the last step.

use std::fmt::Write;

/// One series: its name and `(iteration, value)` points.
pub struct Series<'a> {
    /// Shown above the chart.
    pub name: &'a str,
    /// The points, in iteration order; non-finite values are skipped.
    pub points: Vec<(f64, f64)>,
}

const W: f64 = 220.0;
const H: f64 = 90.0;
const PAD: f64 = 6.0;

/// An SVG chart of `series` (a line with its first and last values labelled), the
/// iterations where the mesh was still intersecting as a red band along the bottom
/// (`intersecting[k]` for the k-th point, when tracked), and `stop` at the end.
pub fn chart(series: &Series<'_>, intersecting: &[Option<bool>], stop: &str) -> String {
    let pts: Vec<(f64, f64)> = series
        .points
        .iter()
        .copied()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{W}\" height=\"{}\" \
         viewBox=\"0 0 {W} {}\" role=\"img\"><title>{}</title>",
        H + 28.0,
        H + 28.0,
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
    let (x0, x1) = pts
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let (y0, y1) = pts
        .iter()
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
    let _ = write!(
        s,
        "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"3\" fill=\"#2b6cb0\"/>\
         <text x=\"{PAD}\" y=\"{}\" font-size=\"10\">{} → {} after {} steps, {}</text></svg>",
        sx(last.0),
        sy(last.1),
        top + H + 9.0,
        short(first.1),
        short(last.1),
        last.0,
        escape(stop)
    );
    s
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
}
