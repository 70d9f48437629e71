//! Gains screen: per stroke, the demo against its DMP reproduction (x(t), y(t) and the path),
//! the gains adjustable with keys, errors updated on every change, and the whole character
//! previewed on the board with its pen-up moves.

use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Style};
use ratatui::symbols::Marker;
use ratatui::text::Line;
use ratatui::widgets::{Axis, Block, Chart, Dataset, GraphType};

use super::{param_list, text_box};
use crate::tui::theme::Theme;
use crate::tui::widgets::canvas::{self, View};

/// What the gains screen shows; positions are board mm, times seconds.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GainsModel {
    /// Selected stroke (0-based) and count.
    pub stroke: (usize, usize),
    /// Demo samples (t s, x mm, y mm).
    pub demo: Vec<[f64; 3]>,
    /// DMP reproduction samples (t s, x mm, y mm).
    pub repro: Vec<[f64; 3]>,
    /// Gains: name and value.
    pub params: Vec<(String, String)>,
    /// Selected gain.
    pub selected: usize,
    /// Metric lines (RMSE, max, end error, duration).
    pub metrics: Vec<String>,
    /// Whole-character preview: polylines and whether the pen is down.
    pub preview: Vec<(Vec<[f64; 2]>, bool)>,
}

fn series(data: &[[f64; 3]], axis: usize) -> Vec<(f64, f64)> {
    data.iter().map(|s| (s[0], s[axis])).collect()
}

fn bounds(values: impl Iterator<Item = f64>, pad_min: f64) -> [f64; 2] {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if !lo.is_finite() {
        return [0.0, 1.0];
    }
    let pad = ((hi - lo) * 0.05).max(pad_min);
    [lo - pad, hi + pad]
}

fn chart(f: &mut Frame, area: Rect, title: &str, m: &GainsModel, axis: usize, t: &Theme) {
    let demo = series(&m.demo, axis);
    let repro = series(&m.repro, axis);
    let (c1, c2) = if t.color { (Color::Gray, Color::LightRed) } else { (Color::Reset, Color::Reset) };
    let data = vec![
        Dataset::default()
            .name("demo")
            .marker(Marker::Braille)
            .graph_type(GraphType::Line)
            .style(Style::new().fg(c1))
            .data(&demo),
        Dataset::default()
            .name("dmp")
            .marker(Marker::Braille)
            .graph_type(GraphType::Line)
            .style(Style::new().fg(c2))
            .data(&repro),
    ];
    let tb = bounds(m.demo.iter().chain(&m.repro).map(|s| s[0]), 0.0);
    let tb = [tb[0].max(0.0), tb[1].max(tb[0] + 1e-3)];
    let yb = bounds(m.demo.iter().chain(&m.repro).map(|s| s[axis]), 0.5);
    let ch = Chart::new(data)
        .block(Block::bordered().title(title.to_string()).border_style(t.dim()))
        .x_axis(
            Axis::default()
                .bounds(tb)
                .labels([format!("{:.2}", tb[0]), format!("{:.2} s", tb[1])])
                .style(t.dim()),
        )
        .y_axis(
            Axis::default()
                .bounds(yb)
                .labels([format!("{:.1}", yb[0]), format!("{:.1}", yb[1])])
                .style(t.dim()),
        );
    f.render_widget(ch, area);
}

/// Draws the gains screen.
pub fn draw(f: &mut Frame, area: Rect, m: &GainsModel, pane: usize, t: &Theme) {
    let [plots, side] =
        Layout::horizontal([Constraint::Percentage(62), Constraint::Percentage(38)]).areas(area);
    let [top, bottom] =
        Layout::vertical([Constraint::Percentage(50), Constraint::Percentage(50)]).areas(plots);
    let [xt, yt] = Layout::horizontal([Constraint::Percentage(50), Constraint::Percentage(50)]).areas(top);
    let [path, preview] =
        Layout::horizontal([Constraint::Percentage(50), Constraint::Percentage(50)]).areas(bottom);
    chart(f, xt, " x(t) mm ", m, 1, t);
    chart(f, yt, " y(t) mm ", m, 2, t);
    let pts = m.demo.iter().chain(&m.repro).map(|s| [s[1], s[2]]);
    let mut v = View::new(canvas::fit_bounds(pts, 0.1));
    v.stroke(&m.demo.iter().map(|s| [s[1], s[2]]).collect::<Vec<_>>(), t.ink(), None);
    v.stroke(&m.repro.iter().map(|s| [s[1], s[2]]).collect::<Vec<_>>(), t.stroke(0), None);
    canvas::draw(f, path, &format!(" path: stroke {}/{} ", m.stroke.0 + 1, m.stroke.1), &v, t.dim());
    let mut pv = View::new(canvas::fit_bounds(m.preview.iter().flat_map(|(p, _)| p.iter().copied()), 0.08));
    for (i, (p, down)) in m.preview.iter().enumerate() {
        let c = if *down { t.stroke(i / 2) } else { t.ink() };
        pv.stroke(p, c, None);
    }
    canvas::draw(f, preview, " character on the board (mm) ", &pv, t.dim());
    let [params, metrics] = Layout::vertical([Constraint::Min(9), Constraint::Length(8)]).areas(side);
    param_list(f, params, " gains (↑↓ select, ←→ change, Tab stroke) ", &m.params, m.selected, pane == 0, t);
    let mut lines: Vec<Line> = m.metrics.iter().map(|s| Line::raw(s.clone())).collect();
    lines.push(Line::styled("f fit all  S save skill", t.dim()));
    text_box(f, metrics, " reproduction ", lines, t);
}
