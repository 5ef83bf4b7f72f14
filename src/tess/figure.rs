//! A tessellated patch drawn as SVG, as the GL specification's figures draw them: the patch's
//! equilateral triangle, corner 0 at the bottom left, 1 at the bottom right, 2 at the top,
//! every triangle's edges, and the points.

use std::fmt::Write as _;

use super::general::GeneralPattern;

/// The drawing's width in SVG units; the height follows the equilateral triangle.
const WIDTH: f64 = 800.0;
const MARGIN: f64 = 24.0;

/// Where the weights (u, v, w) of corners 0, 1, 2 land on the drawing.
fn place(bary: [f32; 3]) -> (f64, f64) {
    let side = WIDTH - 2.0 * MARGIN;
    let height = side * 3f64.sqrt() / 2.0;
    let corners = [(MARGIN, MARGIN + height), (MARGIN + side, MARGIN + height), (WIDTH / 2.0, MARGIN)];
    let [u, v, w] = bary.map(f64::from);
    (u * corners[0].0 + v * corners[1].0 + w * corners[2].0, u * corners[0].1 + v * corners[1].1 + w * corners[2].1)
}

/// The SVG document of `pattern`, titled `title`.
pub fn svg(pattern: &GeneralPattern, title: &str) -> String {
    let side = WIDTH - 2.0 * MARGIN;
    let height = (side * 3f64.sqrt() / 2.0 + 2.0 * MARGIN).ceil();
    let mut out = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{WIDTH}\" height=\"{height}\" viewBox=\"0 0 {WIDTH} {height}\">\n\
         <title>{}</title>\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n\
         <g fill=\"#dde8f4\" stroke=\"#1f3b5c\" stroke-width=\"0.8\" stroke-linejoin=\"round\">\n",
        escape(title)
    );
    for t in &pattern.triangles {
        let [a, b, c] = t.map(|i| place(pattern.points[i as usize]));
        let _ =
            writeln!(out, "<polygon points=\"{:.2},{:.2} {:.2},{:.2} {:.2},{:.2}\"/>", a.0, a.1, b.0, b.1, c.0, c.1);
    }
    out.push_str("</g>\n<g fill=\"#c0392b\">\n");
    for p in &pattern.points {
        let (x, y) = place(*p);
        let _ = writeln!(out, "<circle cx=\"{x:.2}\" cy=\"{y:.2}\" r=\"2\"/>");
    }
    out.push_str("</g>\n</svg>\n");
    out
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tess::general::{Spacing, TessLevels, tessellate};

    #[test]
    fn the_figure_has_a_polygon_per_triangle_and_a_circle_per_point() {
        let p = tessellate(TessLevels { outer: [3.0, 5.0, 2.0], inner: 4.0 }, Spacing::Equal);
        let s = svg(&p, "outer 3, 5, 2 & inner 4");
        assert_eq!(s.matches("<polygon").count(), p.triangles.len());
        assert_eq!(s.matches("<circle").count(), p.points.len());
        assert!(s.contains("&amp;") && s.starts_with("<svg") && s.ends_with("</svg>\n"));
        // Corner 2 (w = 1) at the top middle.
        assert_eq!(place([0.0, 0.0, 1.0]), (WIDTH / 2.0, MARGIN));
    }
}
