use glam::DVec2;

/// Total length of a polyline.
pub fn polyline_length(points: &[DVec2]) -> f64 {
    points.windows(2).map(|w| w[0].distance(w[1])).sum()
}

/// Walks a tip polyline in steps of at most `step`, jumping over segments that
/// lie wholly outside the shelf (tip x ≤ `outside_x`), where the arm touches
/// nothing.
#[derive(Clone, Debug)]
pub struct PathSampler<'a> {
    path: &'a [DVec2],
    step: f64,
    outside_x: f64,
    seg: usize,
    t: f64,
}

impl<'a> PathSampler<'a> {
    /// A sampler over `path`.
    pub fn new(path: &'a [DVec2], step: f64, outside_x: f64) -> Self {
        PathSampler {
            path,
            step,
            outside_x,
            seg: 0,
            t: 0.0,
        }
    }

    /// The first tip position.
    pub fn start(&self) -> Option<DVec2> {
        self.path.first().copied()
    }

    /// The waypoint the last tip given is on or past: `k` once the tip
    /// has reached waypoint `k`.
    pub fn segment(&self) -> usize {
        self.seg
    }
}

impl Iterator for PathSampler<'_> {
    type Item = DVec2;

    /// The next tip position, or `None` at the end of the path.
    fn next(&mut self) -> Option<DVec2> {
        while self.seg + 1 < self.path.len() {
            let (a, b) = (self.path[self.seg], self.path[self.seg + 1]);
            let len = a.distance(b);
            let outside = a.x <= self.outside_x + 1e-9 && b.x <= self.outside_x + 1e-9;
            if outside || self.t + self.step >= len {
                self.seg += 1;
                self.t = 0.0;
                if outside || len > 0.0 {
                    return Some(b);
                }
                continue;
            }
            self.t += self.step;
            return Some(a + (b - a) * (self.t / len));
        }
        None
    }
}
