//! Where things were drawn in the last frame, for the mouse: the screen tabs and the glyph
//! canvas, and how a terminal cell of the canvas maps back to image px. Filled by
//! [`super::draw`], read by [`super::keymap::mouse_lookup`]; no terminal needed.

use ratatui::layout::{Position, Rect};

use super::action::Screen;

/// A braille canvas as drawn: its inner area (terminal cells, inside the border) and the view
/// bounds `[x0, y0, x1, y1]` it showed (y down, image px on the Strokes screen).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CanvasMap {
    /// The cells the canvas painted (inside its border).
    pub inner: Rect,
    /// The view bounds, y down: x0, y0, x1, y1.
    pub bounds: [f64; 4],
}

impl CanvasMap {
    /// The point of the view (image px, y down) under the centre of terminal cell `(col, row)`,
    /// or `None` outside the canvas. Inverts the canvas's own mapping: a cell holds 2×4 braille
    /// dots, dot `i` of `n` across sits at `x0 + i (x1 − x0) / (n − 1)`, and dot rows count down
    /// from `y0` (the view is drawn y-flipped so that image y grows downwards).
    pub fn cell_to_px(&self, col: u16, row: u16) -> Option<[f64; 2]> {
        if !self.inner.contains(Position::new(col, row)) {
            return None;
        }
        let [x0, y0, x1, y1] = self.bounds;
        let dots_x = (self.inner.width as f64 * 2.0 - 1.0).max(1.0);
        let dots_y = (self.inner.height as f64 * 4.0 - 1.0).max(1.0);
        let dot_x = (col - self.inner.x) as f64 * 2.0 + 0.5;
        let dot_y = (row - self.inner.y) as f64 * 4.0 + 1.5;
        Some([x0 + dot_x / dots_x * (x1 - x0), y0 + dot_y / dots_y * (y1 - y0)])
    }
}

/// Hit boxes of the last frame.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Hitboxes {
    /// Each screen tab's cells (padding and title) in the tab bar.
    pub tabs: Vec<(Rect, Screen)>,
    /// The glyph canvas of the Strokes screen, when it was drawn.
    pub strokes_canvas: Option<CanvasMap>,
}

impl Hitboxes {
    /// The screen whose tab covers cell `(col, row)`.
    pub fn tab_at(&self, col: u16, row: u16) -> Option<Screen> {
        self.tabs.iter().find(|(r, _)| r.contains(Position::new(col, row))).map(|(_, s)| *s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn corner_cells_map_to_the_view_corners() {
        // 10×5 cells: 20×20 dots; bounds 0..190 px both ways, so one dot step is 10 px.
        let m = CanvasMap { inner: Rect::new(3, 2, 10, 5), bounds: [0.0, 0.0, 190.0, 190.0] };
        let tl = m.cell_to_px(3, 2).unwrap();
        assert!((tl[0] - 5.0).abs() < 1e-9 && (tl[1] - 15.0).abs() < 1e-9, "{tl:?}");
        let br = m.cell_to_px(12, 6).unwrap();
        assert!((br[0] - 185.0).abs() < 1e-9 && (br[1] - 175.0).abs() < 1e-9, "{br:?}");
        // Image y grows downwards: a lower row is a larger y.
        assert!(m.cell_to_px(3, 3).unwrap()[1] > tl[1]);
    }

    #[test]
    fn cells_outside_the_canvas_map_to_nothing() {
        let m = CanvasMap { inner: Rect::new(3, 2, 10, 5), bounds: [0.0, 0.0, 1.0, 1.0] };
        assert_eq!(m.cell_to_px(2, 2), None);
        assert_eq!(m.cell_to_px(13, 2), None);
        assert_eq!(m.cell_to_px(3, 7), None);
    }

    #[test]
    fn offset_bounds_shift_the_mapping() {
        let a = CanvasMap { inner: Rect::new(0, 0, 10, 5), bounds: [0.0, 0.0, 100.0, 100.0] };
        let b = CanvasMap { bounds: [-50.0, 20.0, 50.0, 120.0], ..a };
        let (pa, pb) = (a.cell_to_px(4, 2).unwrap(), b.cell_to_px(4, 2).unwrap());
        assert!((pb[0] - (pa[0] - 50.0)).abs() < 1e-9 && (pb[1] - (pa[1] + 20.0)).abs() < 1e-9);
    }

    #[test]
    fn tab_lookup_uses_the_boxes() {
        let h = Hitboxes {
            tabs: vec![(Rect::new(0, 0, 9, 1), Screen::Glyph), (Rect::new(10, 0, 11, 1), Screen::Strokes)],
            strokes_canvas: None,
        };
        assert_eq!(h.tab_at(0, 0), Some(Screen::Glyph));
        assert_eq!(h.tab_at(9, 0), None, "the divider is no tab");
        assert_eq!(h.tab_at(20, 0), Some(Screen::Strokes));
        assert_eq!(h.tab_at(5, 1), None);
    }
}
