//! Points and timestamped points: the vocabulary shared by readers, windows and predictors.

/// A position in metres, `[x, y]`, in the scene's ground-plane frame.
pub type Point = [f64; 2];

/// One observation of an agent: time in seconds and position in metres.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StampedPoint {
    /// Time stamp, seconds.
    pub t: f64,
    /// x, metres.
    pub x: f64,
    /// y, metres.
    pub y: f64,
}

impl StampedPoint {
    /// A stamped point from its parts.
    pub fn new(t: f64, x: f64, y: f64) -> Self {
        Self { t, x, y }
    }

    /// The position without the time stamp.
    pub fn point(&self) -> Point {
        [self.x, self.y]
    }
}

/// Euclidean distance between two points.
pub fn distance(a: Point, b: Point) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}
