//! A braille canvas for glyphs, strokes and board traces, in a y-down frame (image px or board
//! mm): layers of points, paths and labels drawn in order.

use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::{Color, Style};
use ratatui::symbols::Marker;
use ratatui::text::Line as TextLine;
use ratatui::widgets::Block;
use ratatui::widgets::canvas::{Canvas, Line, Points};

use crate::tui::hitbox::CanvasMap;

/// One thing to draw. Coordinates are in the view's frame, y down.
#[derive(Debug, Clone)]
pub enum Layer {
    /// Scattered points (ink pixels).
    Points(Vec<(f64, f64)>, Color),
    /// A polyline.
    Path(Vec<[f64; 2]>, Color),
    /// Text at a point.
    Label(f64, f64, String, Color),
}

/// A view: bounds `[x0, y0, x1, y1]` (y down) and its layers.
#[derive(Debug, Clone, Default)]
pub struct View {
    /// Visible region, y down: x0, y0, x1, y1.
    pub bounds: [f64; 4],
    /// Layers, drawn first to last.
    pub layers: Vec<Layer>,
}

impl View {
    /// An empty view of the given bounds.
    pub fn new(bounds: [f64; 4]) -> Self {
        Self { bounds, layers: Vec::new() }
    }

    /// Adds a polyline with a start label (the stroke number) and an arrow tip at its end.
    pub fn stroke(&mut self, pts: &[[f64; 2]], color: Color, label: Option<String>) {
        if pts.is_empty() {
            return;
        }
        self.layers.push(Layer::Path(pts.to_vec(), color));
        if let Some(l) = label {
            self.layers.push(Layer::Label(pts[0][0], pts[0][1], l, color));
        }
        if pts.len() >= 2 {
            let n = pts.len();
            let a = pts[n.saturating_sub(4).min(n - 2)];
            let b = pts[n - 1];
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let len = (dx * dx + dy * dy).sqrt();
            if len > 1e-9 {
                let size = (self.bounds[2] - self.bounds[0]).abs() * 0.03;
                let (ux, uy) = (dx / len * size, dy / len * size);
                for s in [1.0f64, -1.0] {
                    let (c, si) = (0.5f64.cos(), 0.5f64.sin() * s);
                    let tip = [b[0] - (ux * c - uy * si), b[1] - (uy * c + ux * si)];
                    self.layers.push(Layer::Path(vec![b, tip], color));
                }
            }
        }
    }
}

/// Draws a view into `area` with a bordered title; returns where its dots went, for the mouse.
pub fn draw(f: &mut Frame, area: Rect, title: &str, view: &View, border: Style) -> CanvasMap {
    let [x0, y0, x1, y1] = view.bounds;
    let flip = |y: f64| y1 - (y - y0);
    let block = Block::bordered().title(TextLine::from(title.to_string())).border_style(border);
    let map = CanvasMap { inner: block.inner(area), bounds: view.bounds };
    let canvas =
        Canvas::default().block(block).marker(Marker::Braille).x_bounds([x0, x1]).y_bounds([y0, y1]).paint(
            |ctx| {
                for layer in &view.layers {
                    match layer {
                        Layer::Points(pts, color) => {
                            let flipped: Vec<(f64, f64)> = pts.iter().map(|&(x, y)| (x, flip(y))).collect();
                            ctx.draw(&Points { coords: &flipped, color: *color });
                        }
                        Layer::Path(pts, color) => {
                            for w in pts.windows(2) {
                                ctx.draw(&Line {
                                    x1: w[0][0],
                                    y1: flip(w[0][1]),
                                    x2: w[1][0],
                                    y2: flip(w[1][1]),
                                    color: *color,
                                });
                            }
                            if pts.len() == 1 {
                                ctx.draw(&Points { coords: &[(pts[0][0], flip(pts[0][1]))], color: *color });
                            }
                        }
                        Layer::Label(x, y, text, color) => {
                            ctx.print(*x, flip(*y), TextLine::styled(text.clone(), Style::new().fg(*color)));
                        }
                    }
                }
            },
        );
    f.render_widget(canvas, area);
    map
}

/// Bounds that fit all points with a margin, keeping the aspect ratio square.
pub fn fit_bounds(points: impl Iterator<Item = [f64; 2]>, margin: f64) -> [f64; 4] {
    let mut b = [f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY];
    for p in points {
        b = [b[0].min(p[0]), b[1].min(p[1]), b[2].max(p[0]), b[3].max(p[1])];
    }
    if !b.iter().all(|v| v.is_finite()) {
        return [0.0, 0.0, 1.0, 1.0];
    }
    let side = (b[2] - b[0]).max(b[3] - b[1]).max(1e-6) * (1.0 + 2.0 * margin);
    let (cx, cy) = ((b[0] + b[2]) / 2.0, (b[1] + b[3]) / 2.0);
    [cx - side / 2.0, cy - side / 2.0, cx + side / 2.0, cy + side / 2.0]
}
