//! Figures for activeinf: a grid of panels, each a line plot (linear or
//! logarithmic y axis) or a heat map, under a title and an optional shared
//! legend, written as SVG or PNG with plotters; a [`Figure`] holds
//! [`Panel`]s, and a line panel holds [`Series`] drawn with a [`LineStyle`].
//! PNG text needs a TrueType font found at run time ([`find_font`]); SVG
//! needs none. `docs/figures.md` explains how lines, strokes, ticks and text
//! are drawn, and why.
//!
//! ```
//! use activeinf_plot::{find_font, Dash, Figure, LineStyle, Panel, Series, BLACK_RGB, PALETTE};
//!
//! let t: Vec<f64> = (0..=500).map(|k| k as f64 / 100.0).collect();
//! let x = Series::new("x", LineStyle::solid(PALETTE[0]), t.iter().map(|&t| (t, 2.0 - 2.0 * (-t).exp())).collect());
//! let set_point = Series::new("set point", LineStyle::dashed(BLACK_RGB, Dash::Dashed), vec![(0.0, 2.0), (5.0, 2.0)]);
//! let figure = Figure::new(
//!     "Step response",
//!     1,
//!     vec![Panel::lines("Velocity", vec![set_point, x]).x_label("time [s]").y_label("x [m/s]").with_legend()],
//! );
//! let svg = figure.to_svg()?;
//! assert!(svg.contains("Step response"));
//!
//! // PNG text needs a TrueType font; without one, SVG still works.
//! if let Ok(font) = find_font() {
//!     let path = std::env::temp_dir().join("activeinf-plot-step.png");
//!     figure.write_png(&path, font)?;
//! }
//! # Ok::<(), activeinf_plot::PlotError>(())
//! ```
#![warn(missing_docs)]

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::ranged1d::ValueFormatter;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind, FontStyle as BackendFontStyle,
};

/// An sRGB colour.
pub type Rgb = (u8, u8, u8);

/// Black, for reference curves.
pub const BLACK_RGB: Rgb = (0, 0, 0);

/// The Okabe–Ito palette without black: distinct in colour and in brightness,
/// so curves stay apart for colour-blind readers and in greyscale prints.
pub const PALETTE: [Rgb; 7] =
    [(0, 114, 178), (213, 94, 0), (0, 158, 115), (204, 121, 167), (230, 159, 0), (86, 180, 233), (240, 228, 66)];

/// How a line is stroked.
// `DashDot` is the usual name of the style (Matlab's `-.`) even though it
// repeats the type's name.
#[allow(clippy::enum_variant_names)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dash {
    /// Continuous.
    Solid,
    /// Long dashes.
    Dashed,
    /// Dots.
    Dotted,
    /// Alternating dash and dot.
    DashDot,
}

impl Dash {
    /// Lengths in pixels of the drawn and skipped pieces, repeating; empty for
    /// a solid line.
    fn pattern(self) -> &'static [f64] {
        match self {
            Dash::Solid => &[],
            Dash::Dashed => &[9.0, 5.0],
            Dash::Dotted => &[2.0, 4.0],
            Dash::DashDot => &[9.0, 4.0, 2.0, 4.0],
        }
    }
}

/// Colour, dash and width of a line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LineStyle {
    /// Stroke colour.
    pub colour: Rgb,
    /// Dash pattern.
    pub dash: Dash,
    /// Stroke width in pixels.
    pub width: u32,
}

impl LineStyle {
    /// A solid line of width 2.
    pub fn solid(colour: Rgb) -> Self {
        LineStyle { colour, dash: Dash::Solid, width: 2 }
    }

    /// A line of width 2 with the given dash pattern.
    pub fn dashed(colour: Rgb, dash: Dash) -> Self {
        LineStyle { colour, dash, width: 2 }
    }
}

/// One curve: points in data coordinates, drawn in order.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// How it is drawn.
    pub style: LineStyle,
    /// `(x, y)`; a non-finite `y` breaks the line.
    pub points: Vec<(f64, f64)>,
}

impl Series {
    /// A series from its points.
    pub fn new(label: impl Into<String>, style: LineStyle, points: Vec<(f64, f64)>) -> Self {
        Series { label: label.into(), style, points }
    }

    /// A series from abscissae and optional ordinates; `None` leaves a gap.
    pub fn from_samples(
        label: impl Into<String>,
        style: LineStyle,
        x: &[f64],
        y: impl IntoIterator<Item = Option<f64>>,
    ) -> Self {
        let points = x.iter().zip(y).map(|(&x, y)| (x, y.unwrap_or(f64::NAN))).collect();
        Series::new(label, style, points)
    }
}

/// How values map to a y axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Scale {
    /// Linear.
    #[default]
    Linear,
    /// Base-10 logarithmic; values ≤ 0 are not drawn.
    Log,
}

/// A matrix of values drawn as coloured cells over a rectangle of data
/// coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct HeatMap {
    /// `(left, right)` edges.
    pub x: (f64, f64),
    /// `(bottom, top)` edges.
    pub y: (f64, f64),
    /// `values[row][column]`, row 0 at the bottom; non-finite cells stay blank.
    pub values: Vec<Vec<f64>>,
    /// Caption of the colour bar.
    pub colour_label: String,
    /// How values map to colours.
    pub scale: ColourScale,
}

/// How a [`HeatMap`]'s values map to colours.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ColourScale {
    /// Viridis from the smallest to the largest value.
    Sequential,
    /// Blue below `centre`, red above, white at it; each side spans its own
    /// range, so every value below the centre is blue however close it is
    /// (for log₁₀ ρ with centre 0: stable blue, unstable red).
    Diverging {
        /// The value drawn white.
        centre: f64,
    },
}

impl ColourScale {
    /// The position in `0..=1` of `v` on the colour bar of a map whose values
    /// span `lo..=hi`; for [`ColourScale::Diverging`] the centre is at ½.
    pub fn position(self, v: f64, (lo, hi): (f64, f64)) -> f64 {
        let fraction = |v: f64, a: f64, b: f64| if b > a { ((v - a) / (b - a)).clamp(0.0, 1.0) } else { 0.0 };
        match self {
            ColourScale::Sequential => fraction(v, lo, hi),
            ColourScale::Diverging { centre } if v < centre => 0.5 * fraction(v, lo, centre),
            ColourScale::Diverging { centre } => 0.5 + 0.5 * fraction(v, centre, hi),
        }
    }

    /// The colour at position `f` of the bar.
    pub fn colour(self, f: f64) -> Rgb {
        match self {
            ColourScale::Sequential => colour_map(f),
            ColourScale::Diverging { .. } => ramp(&COOLWARM, f),
        }
    }
}

/// What a panel shows.
#[derive(Debug, Clone, PartialEq)]
pub enum Content {
    /// Curves.
    Lines(Vec<Series>),
    /// A heat map with a colour bar.
    HeatMap(HeatMap),
}

/// One plot of a [`Figure`].
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Caption above the plot.
    pub title: String,
    /// Description of the x axis.
    pub x_label: String,
    /// Description of the y axis.
    pub y_label: String,
    /// Mapping of the y axis.
    pub y_scale: Scale,
    /// Fixed x range; `None` fits the data.
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range; `None` fits the data (with a small margin).
    pub y_range: Option<(f64, f64)>,
    /// Whether to draw a legend of this panel's series inside it.
    pub legend: bool,
    /// The curves or the heat map.
    pub content: Content,
}

impl Panel {
    /// A line plot.
    pub fn lines(title: impl Into<String>, series: Vec<Series>) -> Self {
        Panel::with(title.into(), Content::Lines(series))
    }

    /// A heat map.
    pub fn heat_map(title: impl Into<String>, map: HeatMap) -> Self {
        Panel::with(title.into(), Content::HeatMap(map))
    }

    fn with(title: String, content: Content) -> Self {
        Panel {
            title,
            x_label: String::new(),
            y_label: String::new(),
            y_scale: Scale::Linear,
            x_range: None,
            y_range: None,
            legend: false,
            content,
        }
    }

    /// Sets the x axis description.
    pub fn x_label(mut self, label: impl Into<String>) -> Self {
        self.x_label = label.into();
        self
    }

    /// Sets the y axis description.
    pub fn y_label(mut self, label: impl Into<String>) -> Self {
        self.y_label = label.into();
        self
    }

    /// Uses a logarithmic y axis.
    pub fn log_y(mut self) -> Self {
        self.y_scale = Scale::Log;
        self
    }

    /// Fixes the x range.
    pub fn x_range(mut self, lo: f64, hi: f64) -> Self {
        self.x_range = Some((lo, hi));
        self
    }

    /// Fixes the y range; curves outside it are clipped.
    pub fn y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y_range = Some((lo, hi));
        self
    }

    /// Draws a legend of the panel's series in its top right corner.
    pub fn with_legend(mut self) -> Self {
        self.legend = true;
        self
    }
}

/// A titled grid of panels.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Text across the top.
    pub title: String,
    /// Panels per row; rows follow from the number of panels.
    pub columns: usize,
    /// Size of one panel in pixels.
    pub panel_size: (u32, u32),
    /// A legend shared by all panels, under the title, in as many rows as
    /// its entries need; empty for none.
    pub legend: Vec<(String, LineStyle)>,
    /// The panels, row by row.
    pub panels: Vec<Panel>,
}

/// Drawing or writing a figure failed: plotters' error, whose type depends
/// on the backend (SVG or bitmap), kept as its message.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct PlotError {
    message: String,
}

fn plot_error(e: impl std::fmt::Display) -> PlotError {
    PlotError { message: e.to_string() }
}

/// Why [`find_font`] found no font.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FontError {
    /// None of the places looked at has a file.
    #[error(
        "no TrueType font found (looked at {}; set {FONT_ENV} to a .ttf file)",
        .0.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
    )]
    NotFound(Vec<PathBuf>),
    /// The file is not a TrueType font plotters can register.
    #[error("{} is not a usable TrueType font", .0.display())]
    NotTrueType(PathBuf),
}

const TITLE_HEIGHT: u32 = 44;
/// Height of one row of the shared legend.
const LEGEND_HEIGHT: u32 = 30;
/// Space between two entries of a legend row.
const LEGEND_GAP: i32 = 28;
const FAMILY: &str = "sans-serif";
const TITLE_FONT: f64 = 24.0;
const PANEL_TITLE_FONT: f64 = 19.0;
const LABEL_FONT: f64 = 15.0;

impl Figure {
    /// A figure with panels of 640 × 300 pixels and no shared legend.
    pub fn new(title: impl Into<String>, columns: usize, panels: Vec<Panel>) -> Self {
        Figure { title: title.into(), columns: columns.max(1), panel_size: (640, 300), legend: Vec::new(), panels }
    }

    /// Adds a shared legend under the title, broken into rows where it is
    /// wider than the figure.
    pub fn with_legend(mut self, entries: Vec<(String, LineStyle)>) -> Self {
        self.legend = entries;
        self
    }

    /// The shared legend broken into rows that fit the figure's width, as
    /// ranges of entries. The breaks use estimated text widths, the same
    /// for SVG and PNG, so that the figure's size needs no font.
    fn legend_rows(&self) -> Vec<std::ops::Range<usize>> {
        let available = f64::from(self.size_without_legend().0) - 8.0;
        let em = LABEL_FONT / 1.24;
        let width = |label: &str| {
            f64::from(SAMPLE_LENGTH + 6) + label.chars().filter(|&c| !is_combining(c)).count() as f64 * ADVANCE_EM * em
        };
        let mut rows = Vec::new();
        let (mut start, mut used) = (0, 0.0);
        for (i, (label, _)) in self.legend.iter().enumerate() {
            let extra = width(label) + if i > start { f64::from(LEGEND_GAP) } else { 0.0 };
            if i > start && used + extra > available {
                rows.push(start..i);
                (start, used) = (i, width(label));
            } else {
                used += extra;
            }
        }
        if start < self.legend.len() {
            rows.push(start..self.legend.len());
        }
        rows
    }

    fn size_without_legend(&self) -> (u32, u32) {
        (self.panel_size.0 * self.columns as u32, TITLE_HEIGHT + self.panel_size.1 * self.rows() as u32)
    }

    fn rows(&self) -> usize {
        self.panels.len().div_ceil(self.columns).max(1)
    }

    /// Size of the whole figure in pixels.
    pub fn size(&self) -> (u32, u32) {
        let legend = LEGEND_HEIGHT * self.legend_rows().len() as u32;
        let (width, height) = self.size_without_legend();
        (width, height + legend)
    }

    /// The figure as an SVG document. Needs no font file.
    pub fn to_svg(&self) -> Result<String, PlotError> {
        let mut svg = String::new();
        {
            let root = EstimatedText(SVGBackend::with_string(&mut svg, self.size())).into_drawing_area();
            self.render(&root)?;
            root.present().map_err(plot_error)?;
        }
        // plotters' SVG polylines take the viewer's default mitred joins,
        // which overshoot a sharp reversal by up to twice the stroke width
        // (out of the panel at its edge); curves are the only polylines.
        Ok(svg.replace("<polyline ", "<polyline stroke-linejoin=\"round\" "))
    }

    /// Writes the figure as a PNG file; `font` is the proof that a font has
    /// been registered for the text.
    pub fn write_png(&self, path: &Path, font: &Font) -> Result<(), PlotError> {
        let _ = font;
        let root = Raster(BitMapBackend::new(path, self.size())).into_drawing_area();
        self.render(&root)?;
        root.present().map_err(plot_error)
    }

    fn render<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        root.fill(&WHITE).map_err(plot_error)?;
        let (width, _) = self.size();
        let (title, rest) = root.split_vertically(TITLE_HEIGHT);
        title
            .draw_text(
                &self.title,
                &text_style(TITLE_FONT).pos(Pos::new(HPos::Center, VPos::Center)),
                (width as i32 / 2, TITLE_HEIGHT as i32 / 2),
            )
            .map_err(plot_error)?;
        let grid = if self.legend.is_empty() {
            rest
        } else {
            let rows = self.legend_rows();
            let (mut legend, grid) = rest.split_vertically(LEGEND_HEIGHT * rows.len() as u32);
            for row in rows {
                let (this, below) = legend.split_vertically(LEGEND_HEIGHT);
                draw_legend_row(&this, &self.legend[row])?;
                legend = below;
            }
            grid
        };
        let cells = grid.split_evenly((self.rows(), self.columns));
        for (panel, cell) in self.panels.iter().zip(&cells) {
            draw_panel(cell, panel)?;
        }
        Ok(())
    }
}

fn text_style(size: f64) -> TextStyle<'static> {
    TextStyle::from((FAMILY, size).into_font()).color(&BLACK)
}

fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

/// Proof that a TrueType font has been registered for PNG text.
#[derive(Debug)]
pub struct Font {
    _registered: (),
}

/// Environment variable naming a TrueType file to use instead of the
/// standard locations.
pub const FONT_ENV: &str = "ACTIVEINF_FONT";

/// Where Linux distributions, macOS and Windows keep a plain sans-serif
/// TrueType font, most common first.
const FONT_CANDIDATES: &[&str] = &[
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/liberation-sans/LiberationSans-Regular.ttf",
    "/Library/Fonts/Arial.ttf",
    "/System/Library/Fonts/Supplemental/Arial.ttf",
    "C:\\Windows\\Fonts\\arial.ttf",
];

/// Finds a TrueType font ([`FONT_ENV`] if set, else the first of the
/// standard locations that exists) and registers it once per process as the
/// `sans-serif` family. The error says where it looked.
pub fn find_font() -> Result<&'static Font, FontError> {
    static FONT: OnceLock<Result<Font, FontError>> = OnceLock::new();
    FONT.get_or_init(|| {
        let candidates: Vec<PathBuf> = match std::env::var_os(FONT_ENV) {
            Some(path) => vec![PathBuf::from(path)],
            None => FONT_CANDIDATES.iter().map(PathBuf::from).collect(),
        };
        for path in &candidates {
            let Ok(bytes) = std::fs::read(path) else { continue };
            // The registry of plotters keeps `'static` font data; one font is
            // loaded once per process, so leaking it is the simple way.
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            return match plotters::style::register_font(FAMILY, BackendFontStyle::Normal, bytes) {
                Ok(()) => Ok(Font { _registered: () }),
                Err(_) => Err(FontError::NotTrueType(path.clone())),
            };
        }
        Err(FontError::NotFound(candidates))
    })
    .as_ref()
    .map_err(Clone::clone)
}

/// A backend that measures text with an estimate instead of a font, so that
/// an SVG (whose viewer draws the glyphs) needs no font file.
struct EstimatedText<B>(B);

/// Average advance of a sans-serif glyph, in ems (DejaVu Sans digits: 0.64,
/// lower case about 0.58).
const ADVANCE_EM: f64 = 0.6;

/// Definitions of the `DrawingBackend` methods that pass the call unchanged
/// to the wrapped backend `self.0`, for the wrappers below: each names the
/// methods it does not change.
macro_rules! forward_to_inner {
    (@get_size) => {
        fn get_size(&self) -> (u32, u32) {
            self.0.get_size()
        }
    };
    (@ensure_prepared) => {
        fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.0.ensure_prepared()
        }
    };
    (@present) => {
        fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.0.present()
        }
    };
    (@draw_pixel) => {
        fn draw_pixel(
            &mut self,
            point: BackendCoord,
            color: BackendColor,
        ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.0.draw_pixel(point, color)
        }
    };
    (@draw_line) => {
        fn draw_line<S: BackendStyle>(
            &mut self,
            from: BackendCoord,
            to: BackendCoord,
            style: &S,
        ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.0.draw_line(from, to, style)
        }
    };
    (@draw_rect) => {
        fn draw_rect<S: BackendStyle>(
            &mut self,
            upper_left: BackendCoord,
            bottom_right: BackendCoord,
            style: &S,
            fill: bool,
        ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.0.draw_rect(upper_left, bottom_right, style, fill)
        }
    };
    (@draw_path) => {
        fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
            &mut self,
            path: I,
            style: &S,
        ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.0.draw_path(path, style)
        }
    };
    (@draw_circle) => {
        fn draw_circle<S: BackendStyle>(
            &mut self,
            center: BackendCoord,
            radius: u32,
            style: &S,
            fill: bool,
        ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.0.draw_circle(center, radius, style, fill)
        }
    };
    (@fill_polygon) => {
        fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
            &mut self,
            vert: I,
            style: &S,
        ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.0.fill_polygon(vert, style)
        }
    };
    (@draw_text) => {
        fn draw_text<T: BackendTextStyle>(
            &mut self,
            text: &str,
            style: &T,
            pos: BackendCoord,
        ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.0.draw_text(text, style, pos)
        }
    };
    (@estimate_text_size) => {
        fn estimate_text_size<T: BackendTextStyle>(
            &self,
            text: &str,
            style: &T,
        ) -> Result<(u32, u32), DrawingErrorKind<Self::ErrorType>> {
            self.0.estimate_text_size(text, style)
        }
    };
    (@blit_bitmap) => {
        fn blit_bitmap(
            &mut self,
            pos: BackendCoord,
            size: (u32, u32),
            src: &[u8],
        ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
            self.0.blit_bitmap(pos, size, src)
        }
    };
    ($($method:ident),+ $(,)?) => {
        $(forward_to_inner!(@$method);)+
    };
}

impl<B: DrawingBackend> DrawingBackend for EstimatedText<B> {
    type ErrorType = B::ErrorType;

    forward_to_inner!(
        get_size,
        ensure_prepared,
        present,
        draw_pixel,
        draw_line,
        draw_rect,
        draw_path,
        draw_circle,
        fill_polygon,
        draw_text,
        blit_bitmap,
    );

    fn estimate_text_size<T: BackendTextStyle>(
        &self,
        text: &str,
        style: &T,
    ) -> Result<(u32, u32), DrawingErrorKind<B::ErrorType>> {
        // plotters draws a font of size s with an em of s / 1.24 pixels.
        let em = style.size() / 1.24;
        // A combining mark sits on the letter before it and takes no room.
        let width = text.chars().filter(|&c| !is_combining(c)).count() as f64 * ADVANCE_EM * em;
        Ok((width.ceil() as u32, em.ceil() as u32))
    }
}

/// Whether `c` is a combining mark, drawn over the character before it
/// (the blocks of combining diacritical marks, their extensions and
/// supplement, those for symbols, and the half marks).
fn is_combining(c: char) -> bool {
    matches!(c, '\u{0300}'..='\u{036F}'
        | '\u{1AB0}'..='\u{1AFF}'
        | '\u{1DC0}'..='\u{1DFF}'
        | '\u{20D0}'..='\u{20FF}'
        | '\u{FE20}'..='\u{FE2F}')
}

/// The text's base characters (marks removed) and, for each combining mark,
/// the byte offset in that string of the character it sits on and the mark.
/// A mark at the very start has nothing to sit on and is dropped.
fn split_marks(text: &str) -> (String, Vec<(usize, char)>) {
    let mut bases = String::with_capacity(text.len());
    let mut marks = Vec::new();
    let mut last_base = None;
    for c in text.chars() {
        if is_combining(c) {
            if let Some(offset) = last_base {
                marks.push((offset, c));
            }
        } else {
            last_base = Some(bases.len());
            bases.push(c);
        }
    }
    (bases, marks)
}

/// Leftmost and rightmost ink column of a drawn glyph, relative to where it
/// was drawn; `None` for a blank one.
fn ink_columns(pixels: &[(i32, i32, BackendColor)]) -> Option<(i32, i32)> {
    // The renderer reports every pixel of the glyph's box, covered or not.
    let ink = || pixels.iter().filter(|p| p.2.alpha > 0.0).map(|p| p.0);
    Some((ink().min()?, ink().max()?))
}

/// The PNG backend: plotters' bitmap with wide paths drawn segment by
/// segment and combining marks placed over their letters (see the crate
/// documentation for both).
struct Raster<B>(B);

/// Renders `text` unrotated with its first character at the origin and
/// collects the pixels instead of drawing them.
fn glyph_pixels<T: BackendTextStyle, E>(
    style: &T,
    text: &str,
) -> Result<Vec<(i32, i32, BackendColor)>, DrawingErrorKind<E>>
where
    E: std::error::Error + Send + Sync,
{
    let mut pixels = Vec::new();
    style
        .draw(text, (0, 0), |x, y, colour| {
            pixels.push((x, y, colour));
            Ok::<(), E>(())
        })
        .map_err(|e| DrawingErrorKind::FontError(Box::new(e)))?
        .map_err(DrawingErrorKind::DrawingError)?;
    Ok(pixels)
}

impl<B: DrawingBackend> DrawingBackend for Raster<B> {
    type ErrorType = B::ErrorType;

    forward_to_inner!(
        get_size,
        ensure_prepared,
        present,
        draw_pixel,
        draw_line,
        draw_rect,
        draw_circle,
        fill_polygon,
        estimate_text_size,
        blit_bitmap,
    );

    /// A wide path as one rectangle per segment: plotters' polygon of the
    /// whole path mitres every joint, and at a sharp reversal the mitre
    /// point runs off far beyond the curve. From three pixels on, a disc at
    /// each inner vertex rounds the joint; at two the notch a segment
    /// leaves on the outside of a bend is under a pixel.
    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        let width = style.stroke_width();
        if width < 2 {
            return self.0.draw_path(path, style);
        }
        let points: Vec<BackendCoord> = path.into_iter().collect();
        for pair in points.windows(2) {
            if pair[0] != pair[1] {
                self.0.draw_path(pair.iter().copied(), style)?;
            }
        }
        if width >= 3 && points.len() > 2 {
            for &vertex in &points[1..points.len() - 1] {
                self.0.draw_circle(vertex, width / 2, &style.color(), true)?;
            }
        }
        Ok(())
    }

    /// Text as plotters draws it, except that each combining mark is drawn
    /// on its own, its ink centred over the ink of its letter (plotters
    /// would put it after the letter, where its zero advance leaves it).
    fn draw_text<T: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &T,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        if !text.chars().any(is_combining) {
            return self.0.draw_text(text, style, pos);
        }
        if style.color().alpha == 0.0 {
            return Ok(());
        }
        let layout = |s: &str| style.layout_box(s).map_err(|e| DrawingErrorKind::FontError(Box::new(e)));
        let (bases, marks) = split_marks(text);
        let mut pixels = glyph_pixels::<T, B::ErrorType>(style, &bases)?;
        for (offset, mark) in marks {
            let base_end = offset + bases[offset..].chars().next().map_or(0, char::len_utf8);
            let ((prefix_start, _), (prefix_end, _)) = layout(&bases[..offset])?;
            let before = prefix_end - prefix_start;
            let letter = glyph_pixels::<T, B::ErrorType>(style, &bases[offset..base_end])?;
            let Some((lo, hi)) = ink_columns(&letter) else { continue };
            let mark_pixels = glyph_pixels::<T, B::ErrorType>(style, &mark.to_string())?;
            let Some((mark_lo, mark_hi)) = ink_columns(&mark_pixels) else { continue };
            let shift = before + (lo + hi - mark_lo - mark_hi) / 2;
            pixels.extend(mark_pixels.into_iter().map(|(x, y, c)| (x + shift, y, c)));
        }
        // Anchoring and rotation as in plotters' own `draw_text`.
        let ((min_x, min_y), (max_x, max_y)) = layout(&bases)?;
        let (width, height) = (max_x - min_x, max_y - min_y);
        let dx = match style.anchor().h_pos {
            HPos::Left => 0,
            HPos::Right => -width,
            HPos::Center => -width / 2,
        };
        let dy = match style.anchor().v_pos {
            VPos::Top => 0,
            VPos::Center => -height / 2,
            VPos::Bottom => -height,
        };
        let transform = style.transform();
        let (w, h) = self.get_size();
        for (x, y, colour) in pixels {
            let (x, y) = transform.transform(x + dx - min_x, y + dy - min_y);
            let (x, y) = (pos.0 + x, pos.1 + y);
            if x >= 0 && x < w as i32 && y >= 0 && y < h as i32 {
                self.0.draw_pixel((x, y), colour)?;
            }
        }
        Ok(())
    }
}

/// Tick labels: plain decimals for moderate magnitudes, otherwise a short
/// mantissa and exponent, with trailing zeros dropped.
pub fn tick_label(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        return "0".to_string();
    }
    if !(1e-3..1e5).contains(&a) {
        let text = format!("{v:.2e}");
        let (mantissa, exponent) = text.split_once('e').unwrap_or((&text, "0"));
        let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
        return format!("{mantissa}e{exponent}");
    }
    let text = format!("{v:.4}");
    text.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// Fraction of a tick step below which a tick value is rounding residue of
/// the tick arithmetic (`0.1 · k − 0.3`) rather than a value.
const ZERO_SNAP: f64 = 1e-9;

/// `v`, or exactly 0 where it is within [`ZERO_SNAP`] of `step` of zero.
fn snap_to_zero(v: f64, step: f64) -> f64 {
    if v.abs() <= ZERO_SNAP * step {
        0.0
    } else {
        v
    }
}

/// Linear or logarithmic position of `v` in `lo..hi` as a fraction, or `None`
/// where the logarithm does not exist.
fn fraction(v: f64, (lo, hi): (f64, f64), scale: Scale) -> Option<f64> {
    let f = match scale {
        Scale::Linear => (v - lo) / (hi - lo),
        Scale::Log if v > 0.0 => (v.ln() - lo.ln()) / (hi.ln() - lo.ln()),
        Scale::Log => return None,
    };
    f.is_finite().then_some(f)
}

/// The range a panel shows: the fixed one, or the data's with a margin of 5 %
/// (a factor for log axes), widened where the data are constant.
fn fit_range(values: impl Iterator<Item = f64>, scale: Scale, margin: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite() && (scale == Scale::Linear || *v > 0.0)) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return if scale == Scale::Log { (0.1, 10.0) } else { (0.0, 1.0) };
    }
    match scale {
        Scale::Linear => {
            if hi - lo <= f64::EPSILON * hi.abs().max(lo.abs()) {
                let pad = if hi == 0.0 { 1.0 } else { 0.1 * hi.abs() };
                return (lo - pad, hi + pad);
            }
            let pad = if margin { 0.05 * (hi - lo) } else { 0.0 };
            (lo - pad, hi + pad)
        }
        Scale::Log => {
            if hi / lo < 1.0 + 1e-9 {
                return (lo / 2.0, hi * 2.0);
            }
            let factor = if margin { (hi / lo).powf(0.05) } else { 1.0 };
            (lo / factor, hi * factor)
        }
    }
}

fn data_ranges(panel: &Panel) -> ((f64, f64), (f64, f64)) {
    match &panel.content {
        Content::Lines(series) => {
            let points = || series.iter().flat_map(|s| s.points.iter());
            let x = panel.x_range.unwrap_or_else(|| fit_range(points().map(|p| p.0), Scale::Linear, false));
            let in_x = |p: &&(f64, f64)| p.0 >= x.0.min(x.1) && p.0 <= x.0.max(x.1);
            let y = panel.y_range.unwrap_or_else(|| fit_range(points().filter(in_x).map(|p| p.1), panel.y_scale, true));
            (x, y)
        }
        Content::HeatMap(map) => (panel.x_range.unwrap_or(map.x), panel.y_range.unwrap_or(map.y)),
    }
}

/// Pixel geometry of a panel's plotting area, relative to its top left.
struct Frame {
    width: f64,
    height: f64,
    x: (f64, f64),
    y: (f64, f64),
    y_scale: Scale,
}

impl Frame {
    fn map(&self, (x, y): (f64, f64)) -> Option<(f64, f64)> {
        let fx = fraction(x, self.x, Scale::Linear)?;
        let fy = fraction(y, self.y, self.y_scale)?;
        Some((fx * self.width, (1.0 - fy) * self.height))
    }
}

fn draw_panel<DB: DrawingBackend>(cell: &DrawingArea<DB, Shift>, panel: &Panel) -> Result<(), PlotError> {
    let (x, y) = data_ranges(panel);
    let heat = matches!(panel.content, Content::HeatMap(_));
    let mut builder = ChartBuilder::on(cell);
    builder
        .caption(&panel.title, text_style(PANEL_TITLE_FONT))
        .margin(8)
        .margin_right(if heat { 90 } else { 16 })
        .x_label_area_size(if panel.x_label.is_empty() { 30 } else { 48 })
        .y_label_area_size(if panel.y_label.is_empty() { 64 } else { 84 });
    let area = match panel.y_scale {
        Scale::Linear => {
            let mut chart = builder.build_cartesian_2d(x.0..x.1, y.0..y.1).map_err(plot_error)?;
            draw_mesh(&mut chart, panel, (x, y))?;
            chart.plotting_area().strip_coord_spec()
        }
        Scale::Log => {
            let mut chart = builder.build_cartesian_2d(x.0..x.1, (y.0..y.1).log_scale()).map_err(plot_error)?;
            draw_mesh(&mut chart, panel, (x, y))?;
            chart.plotting_area().strip_coord_spec()
        }
    };
    let (w, h) = area.dim_in_pixel();
    let frame = Frame { width: f64::from(w), height: f64::from(h), x, y, y_scale: panel.y_scale };
    match &panel.content {
        Content::Lines(series) => {
            for s in series {
                draw_series(&area, &frame, s)?;
            }
            if panel.legend {
                let entries: Vec<(String, LineStyle)> = series.iter().map(|s| (s.label.clone(), s.style)).collect();
                draw_legend_box(&area, &entries)?;
            }
        }
        Content::HeatMap(map) => {
            let (lo, hi) = draw_heat_map(&area, &frame, map)?;
            let base = cell.get_base_pixel();
            let plot = area.get_base_pixel();
            let origin = (plot.0 - base.0 + w as i32 + 14, plot.1 - base.1);
            draw_colour_bar(cell, origin, h as i32, (lo, hi), map.scale, &map.colour_label)?;
        }
    }
    Ok(())
}

fn draw_mesh<DB: DrawingBackend, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<RangedCoordf64, Y>>,
    panel: &Panel,
    ranges: ((f64, f64), (f64, f64)),
) -> Result<(), PlotError>
where
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    // plotters asks for at most this many ticks, so its step is at least
    // the span over the count.
    const X_TICKS: usize = 8;
    const Y_TICKS: usize = 6;
    let (x, y) = ranges;
    let x_step = (x.1 - x.0).abs() / X_TICKS as f64;
    // A log axis has no zero to snap to, and its small ticks are real.
    let y_step = if panel.y_scale == Scale::Linear { (y.1 - y.0).abs() / Y_TICKS as f64 } else { 0.0 };
    let x_format = |v: &f64| tick_label(snap_to_zero(*v, x_step));
    let y_format = |v: &f64| tick_label(snap_to_zero(*v, y_step));
    chart
        .configure_mesh()
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .x_label_formatter(&x_format)
        .y_label_formatter(&y_format)
        .x_labels(X_TICKS)
        .y_labels(Y_TICKS)
        .max_light_lines(4)
        .label_style(text_style(LABEL_FONT))
        .axis_desc_style(text_style(LABEL_FONT))
        .bold_line_style(RGBColor(0, 0, 0).mix(0.12))
        .light_line_style(RGBColor(0, 0, 0).mix(0.04))
        .draw()
        .map_err(plot_error)
}

/// Clips the segment `a`–`b` to `0..=w × 0..=h` (Liang–Barsky); `None` when
/// it lies outside.
fn clip(a: (f64, f64), b: (f64, f64), w: f64, h: f64) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [(-dx, a.0), (dx, w - a.0), (-dy, a.1), (dy, h - a.1)] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    (t0 <= t1).then_some(((a.0 + t0 * dx, a.1 + t0 * dy), (a.0 + t1 * dx, a.1 + t1 * dy)))
}

/// Breaks a series into the visible polylines of its clipped segments, in
/// pixels. A point that cannot be mapped (non-finite, or ≤ 0 on a log axis)
/// ends a polyline.
fn visible_polylines(frame: &Frame, points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let mut lines: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    let mut previous: Option<(f64, f64)> = None;
    let flush = |current: &mut Vec<(f64, f64)>, lines: &mut Vec<Vec<(f64, f64)>>| {
        if current.len() > 1 {
            lines.push(std::mem::take(current));
        } else {
            current.clear();
        }
    };
    for &p in points {
        let mapped = if p.0.is_finite() && p.1.is_finite() { frame.map(p) } else { None };
        let Some(q) = mapped else {
            flush(&mut current, &mut lines);
            previous = None;
            continue;
        };
        if let Some(prev) = previous {
            match clip(prev, q, frame.width, frame.height) {
                Some((a, b)) => {
                    if current.last() != Some(&a) {
                        flush(&mut current, &mut lines);
                        current.push(a);
                    }
                    current.push(b);
                    if b != q {
                        flush(&mut current, &mut lines);
                    }
                }
                None => flush(&mut current, &mut lines),
            }
        }
        previous = Some(q);
    }
    flush(&mut current, &mut lines);
    lines
}

/// Cuts a polyline into the drawn pieces of a dash pattern, carrying the
/// phase along it; a solid pattern returns it whole.
fn dash_polyline(line: &[(f64, f64)], pattern: &[f64]) -> Vec<Vec<(f64, f64)>> {
    if pattern.is_empty() {
        return vec![line.to_vec()];
    }
    let mut pieces = Vec::new();
    let (mut index, mut left) = (0usize, pattern[0]);
    let mut piece: Vec<(f64, f64)> = vec![line[0]];
    for pair in line.windows(2) {
        let (mut a, b) = (pair[0], pair[1]);
        let mut length = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
        while length > left {
            let t = left / length;
            let cut = (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
            if index % 2 == 0 {
                piece.push(cut);
                pieces.push(std::mem::take(&mut piece));
            } else {
                piece = vec![cut];
            }
            length -= left;
            a = cut;
            index = (index + 1) % pattern.len();
            left = pattern[index];
        }
        left -= length;
        if index % 2 == 0 {
            piece.push(b);
        }
    }
    if index % 2 == 0 && piece.len() > 1 {
        pieces.push(piece);
    }
    pieces
}

fn to_pixels(line: &[(f64, f64)]) -> Vec<(i32, i32)> {
    let mut out: Vec<(i32, i32)> = Vec::with_capacity(line.len());
    for &(x, y) in line {
        let p = (x.round() as i32, y.round() as i32);
        // Consecutive points on one pixel add nothing but work.
        if out.last() != Some(&p) {
            out.push(p);
        }
    }
    if out.len() == 1 {
        out.push(out[0]);
    }
    out
}

fn stroke(style: LineStyle) -> ShapeStyle {
    Color::stroke_width(&rgb(style.colour), style.width)
}

fn draw_series<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    frame: &Frame,
    series: &Series,
) -> Result<(), PlotError> {
    for line in visible_polylines(frame, &series.points) {
        for piece in dash_polyline(&line, series.style.dash.pattern()) {
            area.draw(&PathElement::new(to_pixels(&piece), stroke(series.style))).map_err(plot_error)?;
        }
    }
    Ok(())
}

/// A short sample of a line style, `length` pixels wide, centred vertically at `y`.
fn draw_sample<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    (x, y): (i32, i32),
    length: i32,
    style: LineStyle,
) -> Result<(), PlotError> {
    let line = [(f64::from(x), f64::from(y)), (f64::from(x + length), f64::from(y))];
    for piece in dash_polyline(&line, style.dash.pattern()) {
        area.draw(&PathElement::new(to_pixels(&piece), stroke(style))).map_err(plot_error)?;
    }
    Ok(())
}

const SAMPLE_LENGTH: i32 = 36;

fn text_width<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, text: &str, size: f64) -> i32 {
    area.estimate_text_size(text, &text_style(size)).map(|(w, _)| w as i32).unwrap_or(0)
}

/// One centred row of the shared legend: samples and labels.
fn draw_legend_row<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(String, LineStyle)],
) -> Result<(), PlotError> {
    let (w, h) = area.dim_in_pixel();
    let widths: Vec<i32> = entries.iter().map(|(label, _)| text_width(area, label, LABEL_FONT)).collect();
    let total: i32 =
        widths.iter().map(|w| SAMPLE_LENGTH + 6 + w).sum::<i32>() + LEGEND_GAP * (entries.len() as i32 - 1);
    let mut x = ((w as i32 - total) / 2).max(4);
    let y = h as i32 / 2;
    let style = text_style(LABEL_FONT).pos(Pos::new(HPos::Left, VPos::Center));
    for ((label, line), width) in entries.iter().zip(widths) {
        draw_sample(area, (x, y), SAMPLE_LENGTH, *line)?;
        area.draw_text(label, &style, (x + SAMPLE_LENGTH + 6, y)).map_err(plot_error)?;
        x += SAMPLE_LENGTH + 6 + width + LEGEND_GAP;
    }
    Ok(())
}

/// A panel's own legend, stacked in a box in the top right corner.
fn draw_legend_box<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(String, LineStyle)],
) -> Result<(), PlotError> {
    if entries.is_empty() {
        return Ok(());
    }
    let (w, _) = area.dim_in_pixel();
    let line_height = 20;
    let label_width = entries.iter().map(|(label, _)| text_width(area, label, LABEL_FONT)).max().unwrap_or(0);
    let box_width = SAMPLE_LENGTH + 6 + label_width + 16;
    let box_height = line_height * entries.len() as i32 + 8;
    let (x0, y0) = (w as i32 - box_width - 6, 6);
    area.draw(&Rectangle::new([(x0, y0), (x0 + box_width, y0 + box_height)], WHITE.mix(0.85).filled()))
        .map_err(plot_error)?;
    area.draw(&Rectangle::new([(x0, y0), (x0 + box_width, y0 + box_height)], BLACK.mix(0.3))).map_err(plot_error)?;
    let style = text_style(LABEL_FONT).pos(Pos::new(HPos::Left, VPos::Center));
    for (i, (label, line)) in entries.iter().enumerate() {
        let y = y0 + 4 + line_height * i as i32 + line_height / 2;
        draw_sample(area, (x0 + 6, y), SAMPLE_LENGTH, *line)?;
        area.draw_text(label, &style, (x0 + 12 + SAMPLE_LENGTH, y)).map_err(plot_error)?;
    }
    Ok(())
}

/// `points` (in order of x) thinned to at most about `max` points by keeping
/// the smallest and the largest y of each run of consecutive points, so
/// that a curve drawn from it has the same envelope: peaks (the start-up
/// peaks of a generalised output) and the band of a noisy trace survive,
/// which plain decimation would lose. A run holding a non-finite y keeps it
/// too, so gaps stay gaps. Curves of at most `max` points come back whole.
pub fn thin(points: &[(f64, f64)], max: usize) -> Vec<(f64, f64)> {
    if points.len() <= max.max(2) {
        return points.to_vec();
    }
    let run = points.len().div_ceil(max.max(2) / 2);
    let mut thinned = Vec::with_capacity(max + 2);
    for chunk in points.chunks(run) {
        if let Some(gap) = chunk.iter().find(|p| !p.1.is_finite()) {
            thinned.push(*gap);
            continue;
        }
        let by_value = |a: &&(f64, f64), b: &&(f64, f64)| a.1.total_cmp(&b.1);
        let (Some(lo), Some(hi)) = (chunk.iter().min_by(by_value), chunk.iter().max_by(by_value)) else { continue };
        // In order of x, so the line runs through both.
        if lo.0 <= hi.0 {
            thinned.extend([*lo, *hi]);
        } else {
            thinned.extend([*hi, *lo]);
        }
    }
    thinned
}

/// Viridis, sampled at nine points; values between are interpolated.
const VIRIDIS: [Rgb; 9] = [
    (68, 1, 84),
    (71, 44, 122),
    (59, 81, 139),
    (44, 113, 142),
    (33, 144, 141),
    (39, 173, 129),
    (92, 200, 99),
    (170, 220, 50),
    (253, 231, 37),
];

/// Moreland's cool-warm diverging map, white at the middle.
const COOLWARM: [Rgb; 5] = [(59, 76, 192), (141, 176, 254), (242, 242, 242), (244, 154, 123), (180, 4, 38)];

/// The colour of `f` in `0..=1` (clamped) on the viridis map.
pub fn colour_map(f: f64) -> Rgb {
    ramp(&VIRIDIS, f)
}

/// Linear interpolation along `stops` at `f` in `0..=1` (clamped; NaN is 0).
fn ramp(stops: &[Rgb], f: f64) -> Rgb {
    let f = if f.is_finite() { f.clamp(0.0, 1.0) } else { 0.0 };
    let position = f * (stops.len() - 1) as f64;
    let i = (position.floor() as usize).min(stops.len() - 2);
    let t = position - i as f64;
    let mix = |a: u8, b: u8| (f64::from(a) + t * (f64::from(b) - f64::from(a))).round() as u8;
    let (a, b) = (stops[i], stops[i + 1]);
    (mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Draws the cells and returns the value range the colours span.
fn draw_heat_map<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    frame: &Frame,
    map: &HeatMap,
) -> Result<(f64, f64), PlotError> {
    let (lo, hi) = fit_range(map.values.iter().flatten().copied(), Scale::Linear, false);
    let rows = map.values.len();
    for (r, row) in map.values.iter().enumerate() {
        let columns = row.len();
        for (c, &v) in row.iter().enumerate() {
            if !v.is_finite() {
                continue;
            }
            let x0 = map.x.0 + (map.x.1 - map.x.0) * c as f64 / columns as f64;
            let x1 = map.x.0 + (map.x.1 - map.x.0) * (c + 1) as f64 / columns as f64;
            let y0 = map.y.0 + (map.y.1 - map.y.0) * r as f64 / rows as f64;
            let y1 = map.y.0 + (map.y.1 - map.y.0) * (r + 1) as f64 / rows as f64;
            let (Some(a), Some(b)) = (frame.map((x0, y1)), frame.map((x1, y0))) else { continue };
            let clamp = |p: (f64, f64)| (p.0.clamp(0.0, frame.width), p.1.clamp(0.0, frame.height));
            let (a, b) = (clamp(a), clamp(b));
            let colour = rgb(map.scale.colour(map.scale.position(v, (lo, hi))));
            let corners = [(a.0.floor() as i32, a.1.floor() as i32), (b.0.ceil() as i32, b.1.ceil() as i32)];
            area.draw(&Rectangle::new(corners, colour.filled())).map_err(plot_error)?;
        }
    }
    Ok((lo, hi))
}

fn draw_colour_bar<DB: DrawingBackend>(
    cell: &DrawingArea<DB, Shift>,
    (x, y): (i32, i32),
    height: i32,
    (lo, hi): (f64, f64),
    scale: ColourScale,
    label: &str,
) -> Result<(), PlotError> {
    let width = 14;
    for i in 0..height.max(1) {
        let colour = rgb(scale.colour(1.0 - f64::from(i) / f64::from(height.max(1))));
        cell.draw(&Rectangle::new([(x, y + i), (x + width, y + i + 1)], colour.filled())).map_err(plot_error)?;
    }
    cell.draw(&Rectangle::new([(x, y), (x + width, y + height)], BLACK.mix(0.5))).map_err(plot_error)?;
    let style = text_style(LABEL_FONT - 2.0).pos(Pos::new(HPos::Left, VPos::Center));
    cell.draw_text(&tick_label(hi), &style, (x + width + 4, y)).map_err(plot_error)?;
    cell.draw_text(&tick_label(lo), &style, (x + width + 4, y + height)).map_err(plot_error)?;
    if let ColourScale::Diverging { centre } = scale {
        let tick = BLACK.mix(0.7);
        cell.draw(&PathElement::new([(x - 3, y + height / 2), (x + width + 3, y + height / 2)], tick))
            .map_err(plot_error)?;
        cell.draw_text(&tick_label(centre), &style, (x + width + 4, y + height / 2)).map_err(plot_error)?;
    }
    if !label.is_empty() {
        let style = text_style(LABEL_FONT - 2.0).pos(Pos::new(HPos::Left, VPos::Center));
        // A diverging bar has its centre tick at half height; the caption moves up.
        let at = if matches!(scale, ColourScale::Diverging { .. }) { height / 4 } else { height / 2 };
        cell.draw_text(label, &style, (x + width + 4, y + at)).map_err(plot_error)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The font errors name the places looked at, or the unusable file.
    #[test]
    fn font_errors_say_where_and_what() {
        let missing = FontError::NotFound(vec![PathBuf::from("/a.ttf"), PathBuf::from("/b.ttf")]);
        assert_eq!(
            missing.to_string(),
            "no TrueType font found (looked at /a.ttf, /b.ttf; set ACTIVEINF_FONT to a .ttf file)"
        );
        let unusable = FontError::NotTrueType(PathBuf::from("/c.txt"));
        assert_eq!(unusable.to_string(), "/c.txt is not a usable TrueType font");
    }

    fn frame() -> Frame {
        Frame { width: 100.0, height: 50.0, x: (0.0, 10.0), y: (-1.0, 1.0), y_scale: Scale::Linear }
    }

    #[test]
    fn tick_labels_are_short() {
        assert_eq!(tick_label(0.0), "0");
        assert_eq!(tick_label(2.5), "2.5");
        assert_eq!(tick_label(-10.0), "-10");
        assert_eq!(tick_label(0.0015), "0.0015");
        assert_eq!(tick_label(2.5e-7), "2.5e-7");
        assert_eq!(tick_label(1e8), "1e8");
    }

    #[test]
    fn zero_ticks_lose_their_rounding_residue() {
        assert_eq!(tick_label(snap_to_zero(-2.7755575615628914e-17, 0.05)), "0");
        assert_eq!(tick_label(snap_to_zero(0.1 * 3.0 - 0.3, 0.1)), "0");
        // Real values, however small, stay.
        assert_eq!(snap_to_zero(1e-12, 1e-12), 1e-12);
        assert_eq!(snap_to_zero(-0.05, 0.05), -0.05);
        // A log axis passes no step and keeps its decades.
        assert_eq!(snap_to_zero(1e-13, 0.0), 1e-13);
    }

    #[test]
    fn combining_marks_are_split_from_their_letters() {
        let (bases, marks) = split_marks("w\u{303}, x\u{303}\u{304}, ỹ");
        assert_eq!(bases, "w, x, ỹ");
        assert_eq!(marks, vec![(0, '\u{303}'), (3, '\u{303}'), (3, '\u{304}')]);
        // Nothing to sit on: dropped.
        assert_eq!(split_marks("\u{303}a"), ("a".to_string(), vec![]));
        assert!(is_combining('\u{20D7}') && !is_combining('μ') && !is_combining('ũ'));
    }

    /// Rows holding any non-white pixel after drawing `path` at `width`.
    fn inked_rows(path: &[(i32, i32)], width: u32) -> (u32, u32) {
        let (w, h) = (120u32, 200u32);
        let mut buffer = vec![255u8; (w * h * 3) as usize];
        {
            let mut backend = Raster(BitMapBackend::with_buffer(&mut buffer, (w, h)));
            let style = Color::stroke_width(&RGBColor(0, 114, 178), width);
            backend.draw_path(path.iter().copied(), &style).unwrap();
            backend.present().unwrap();
        }
        let inked = |row: u32| buffer[(row * w * 3) as usize..((row + 1) * w * 3) as usize].iter().any(|&b| b != 255);
        let rows: Vec<u32> = (0..h).filter(|&r| inked(r)).collect();
        (rows[0], *rows.last().unwrap())
    }

    #[test]
    fn wide_jagged_strokes_stay_near_the_curve() {
        // A curve reversing at every sample between rows 90 and 110, three
        // samples a pixel column (as a 5 s trace at 1 ms over a few hundred
        // pixels): a mitred polygon of it sends spikes far above and below.
        let zigzag: Vec<(i32, i32)> =
            (0..300).map(|k| (10 + k / 3, if k % 2 == 0 { 90 + k % 7 } else { 110 - k % 5 })).collect();
        for width in [2, 3, 5] {
            let (top, bottom) = inked_rows(&zigzag, width);
            let reach = width.div_ceil(2) + 1;
            assert!(top + reach >= 90 && bottom <= 110 + reach, "width {width}: rows {top}..={bottom}");
        }
    }

    #[test]
    fn thinning_keeps_peaks_and_gaps() {
        let points: Vec<(f64, f64)> = (0..100_000).map(|k| (k as f64, if k == 12_345 { 1e6 } else { 0.0 })).collect();
        let thinned = thin(&points, 1000);
        assert!(thinned.len() <= 1002);
        assert!(thinned.contains(&(12_345.0, 1e6)));
        assert!(thinned.windows(2).all(|w| w[0].0 <= w[1].0));
        let mut gappy = points.clone();
        gappy[500].1 = f64::NAN;
        assert!(thin(&gappy, 1000).iter().any(|p| p.1.is_nan()));
        assert_eq!(thin(&points[..10], 1000), points[..10].to_vec());
    }

    #[test]
    fn segments_are_clipped_to_the_frame() {
        let f = frame();
        // From inside to far above the top: ends on the top edge.
        let lines = visible_polylines(&f, &[(0.0, 0.0), (5.0, 0.0), (5.0, 100.0)]);
        assert_eq!(lines.len(), 1);
        let last = *lines[0].last().unwrap();
        assert!((last.0 - 50.0).abs() < 1e-9 && last.1.abs() < 1e-9, "{last:?}");
        // Entirely outside: nothing.
        assert!(visible_polylines(&f, &[(1.0, 5.0), (2.0, 6.0)]).is_empty());
        // A gap splits the line.
        let lines = visible_polylines(&f, &[(0.0, 0.0), (1.0, 0.0), (2.0, f64::NAN), (3.0, 0.0), (4.0, 0.0)]);
        assert_eq!(lines.len(), 2);
    }

    #[test]
    fn log_axes_skip_non_positive_values() {
        let f = Frame { y: (1e-3, 1e3), y_scale: Scale::Log, ..frame() };
        assert_eq!(f.map((0.0, 1.0)).map(|p| p.1), Some(25.0));
        assert!(f.map((0.0, 0.0)).is_none());
        let lines = visible_polylines(&f, &[(0.0, 1.0), (1.0, 10.0), (2.0, -1.0), (3.0, 1.0), (4.0, 2.0)]);
        assert_eq!(lines.len(), 2);
        assert_eq!(fit_range([1e-4, 0.0, -3.0, 10.0].into_iter(), Scale::Log, false), (1e-4, 10.0));
    }

    #[test]
    fn dashes_follow_the_pattern() {
        let line = [(0.0, 0.0), (30.0, 0.0)];
        let pieces = dash_polyline(&line, &[9.0, 5.0]);
        // 0–9, 14–23, 28–30.
        assert_eq!(pieces.len(), 3);
        assert_eq!(pieces[1], vec![(14.0, 0.0), (23.0, 0.0)]);
        assert_eq!(dash_polyline(&line, &[]).len(), 1);
        // The phase carries across vertices.
        let bent = [(0.0, 0.0), (5.0, 0.0), (5.0, 10.0)];
        let pieces = dash_polyline(&bent, &[9.0, 5.0]);
        assert_eq!(pieces[0], vec![(0.0, 0.0), (5.0, 0.0), (5.0, 4.0)]);
    }

    #[test]
    fn svg_needs_no_font_and_has_every_panel() {
        let x: Vec<f64> = (0..50).map(|k| k as f64 / 10.0).collect();
        let sine = Series::new("sin", LineStyle::solid(PALETTE[0]), x.iter().map(|&t| (t, t.sin())).collect());
        let gappy = Series::from_samples(
            "gaps",
            LineStyle::dashed(PALETTE[1], Dash::DashDot),
            &x,
            x.iter().map(|&t| (t > 1.0).then_some(t.cos())),
        );
        let decay = Series::new("exp", LineStyle::solid(PALETTE[2]), x.iter().map(|&t| (t, (-t).exp())).collect());
        let map = HeatMap {
            x: (0.0, 1.0),
            y: (0.0, 2.0),
            values: vec![vec![0.0, 1.0], vec![2.0, f64::NAN]],
            colour_label: "v".into(),
            scale: ColourScale::Sequential,
        };
        let figure = Figure::new(
            "Test figure",
            2,
            vec![
                Panel::lines("lines", vec![sine, gappy]).x_label("t [s]").y_range(-0.5, 0.5).with_legend(),
                Panel::lines("log", vec![decay]).log_y().y_label("F"),
                Panel::heat_map("heat", map),
            ],
        )
        .with_legend(vec![("shared".into(), LineStyle::dashed(BLACK_RGB, Dash::Dotted))]);
        assert_eq!(figure.size(), (1280, 44 + 30 + 600));
        let svg = figure.to_svg().unwrap();
        for text in ["Test figure", "lines", "log", "heat", "shared", "t [s]", "<polyline", "<rect"] {
            assert!(svg.contains(text), "missing {text}");
        }
    }

    #[test]
    fn wide_shared_legends_wrap() {
        let entry = |i: usize| (format!("a rather long legend entry number {i}"), LineStyle::solid(PALETTE[0]));
        let panel = || Panel::lines("p", vec![]);
        let one = Figure::new("t", 1, vec![panel()]).with_legend(vec![entry(0)]);
        assert_eq!(one.legend_rows(), vec![0..1]);
        let many = Figure::new("t", 1, vec![panel()]).with_legend((0..6).map(entry).collect());
        let rows = many.legend_rows();
        assert!(rows.len() > 1, "{rows:?}");
        assert_eq!(rows.first().map(|r| r.start), Some(0));
        assert_eq!(rows.last().map(|r| r.end), Some(6));
        assert!(rows.windows(2).all(|w| w[0].end == w[1].start));
        assert_eq!(many.size().1, TITLE_HEIGHT + LEGEND_HEIGHT * rows.len() as u32 + 300);
        assert!(Figure::new("t", 1, vec![panel()]).legend_rows().is_empty());
    }

    #[test]
    fn diverging_scale_puts_the_centre_in_the_middle() {
        let scale = ColourScale::Diverging { centre: 0.0 };
        let range = (-1e-5, 3.0);
        assert_eq!(scale.position(0.0, range), 0.5);
        assert_eq!(scale.position(-1e-5, range), 0.0);
        assert_eq!(scale.position(3.0, range), 1.0);
        // Barely below the centre is still on the blue side, however small.
        assert!(scale.position(-1e-9, range) < 0.5);
        assert!(scale.position(1.5, range) > 0.5 && scale.position(1.5, range) < 1.0);
        assert_eq!(scale.colour(0.0), COOLWARM[0]);
        assert_eq!(scale.colour(0.5), COOLWARM[2]);
        assert_eq!(scale.colour(1.0), COOLWARM[4]);
        // All values on one side: the other half of the bar stays unused.
        assert_eq!(scale.position(-0.5, (-1.0, -0.5)), 0.25);
        assert_eq!(ColourScale::Sequential.position(2.0, (1.0, 3.0)), 0.5);
    }

    #[test]
    fn colour_map_spans_viridis() {
        assert_eq!(colour_map(0.0), VIRIDIS[0]);
        assert_eq!(colour_map(1.0), VIRIDIS[8]);
        assert_eq!(colour_map(f64::NAN), VIRIDIS[0]);
        assert_eq!(colour_map(2.0), VIRIDIS[8]);
    }
}
