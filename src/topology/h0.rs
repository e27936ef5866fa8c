use glam::DVec2;
use spade::{DelaunayTriangulation, HasPosition, Point2, Triangulation};

/// Above this many points the edges come from a Delaunay triangulation, which
/// always holds a Euclidean minimum spanning tree; below it, from all pairs.
const DENSE_LIMIT: usize = 48;

/// One H0 bar. Every bar is born at 0; the one essential bar dies at infinity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bar {
    /// Always 0 for H0 of a Rips filtration.
    pub birth: f64,
    /// Filtration value of the merge that ends the bar, or `f64::INFINITY`.
    pub death: f64,
}

/// An edge `(i, j, length)` of the filtration.
pub type Edge = (usize, usize, f64);

/// The merge edges of Kruskal's algorithm over the Rips filtration, in
/// filtration order: their lengths are the H0 deaths, zero-length ones included.
pub fn spanning_edges(points: &[DVec2]) -> Vec<Edge> {
    let mut edges = if points.len() <= DENSE_LIMIT {
        dense_edges(points)
    } else {
        sparse_edges(points)
    };
    edges.sort_by(|a, b| a.2.total_cmp(&b.2).then((a.0, a.1).cmp(&(b.0, b.1))));
    let mut sets = UnionFind::new(points.len());
    edges.retain(|&(i, j, _)| sets.union(i, j));
    edges
}

/// The finite H0 deaths, ascending, with zero-length bars dropped as Ripser does.
pub fn h0_deaths(points: &[DVec2]) -> Vec<f64> {
    spanning_edges(points)
        .into_iter()
        .map(|e| e.2)
        .filter(|&d| d > 0.0)
        .collect()
}

/// The H0 diagram: finite bars by death, then the essential bar (none for no points).
pub fn h0_bars(points: &[DVec2]) -> Vec<Bar> {
    let essential = (!points.is_empty()).then_some(f64::INFINITY);
    h0_deaths(points)
        .into_iter()
        .chain(essential)
        .map(|death| Bar { birth: 0.0, death })
        .collect()
}

/// The Euclidean distance, kept finite where its square is not (points
/// 1e200 apart); the same bits as `DVec2::distance` wherever that is
/// finite.
fn distance(a: DVec2, b: DVec2) -> f64 {
    let d = a.distance(b);
    if d.is_finite() {
        d
    } else {
        (a.x - b.x).hypot(a.y - b.y)
    }
}

fn dense_edges(points: &[DVec2]) -> Vec<Edge> {
    let mut edges = Vec::with_capacity(points.len() * points.len().saturating_sub(1) / 2);
    for i in 0..points.len() {
        for j in i + 1..points.len() {
            edges.push((i, j, distance(points[i], points[j])));
        }
    }
    edges
}

/// Edges that hold a Euclidean minimum spanning tree, in O(n log n): exact
/// duplicates tied to their first copy at length 0, then consecutive points
/// along the line when every point lies on one (where a triangulation
/// degrades to quadratic time), else the Delaunay edges. The triangulation
/// sees the points moved into the unit square, so no coordinate is too
/// small or too large for spade; the lengths are the points' own.
fn sparse_edges(points: &[DVec2]) -> Vec<Edge> {
    let mut order: Vec<usize> = (0..points.len()).collect();
    let key = |i: &usize| (points[*i].x, points[*i].y);
    order.sort_by(|a, b| {
        let (ka, kb) = (key(a), key(b));
        ka.0.total_cmp(&kb.0)
            .then(ka.1.total_cmp(&kb.1))
            .then(a.cmp(b))
    });
    let mut edges = Vec::new();
    let mut unique: Vec<usize> = Vec::with_capacity(points.len());
    for &i in &order {
        match unique.last() {
            Some(&u) if points[u] == points[i] => edges.push((u.min(i), u.max(i), 0.0)),
            _ => unique.push(i),
        }
    }
    // A first copy is the smallest index of its duplicates (sorted ties by index).
    let length = |i: usize, j: usize| (i.min(j), i.max(j), distance(points[i], points[j]));
    if let Some(line) = along_one_line(points, &unique) {
        edges.extend(line.windows(2).map(|w| length(w[0], w[1])));
        return edges;
    }
    let (lo, span) = bounds(points, &unique);
    let vertices: Vec<Indexed> = unique
        .iter()
        .map(|&i| {
            let q = (points[i] - lo) / span;
            let snap = |v: f64| {
                if v.abs() < spade::MIN_ALLOWED_VALUE {
                    0.0
                } else {
                    v
                }
            };
            Indexed(Point2::new(snap(q.x), snap(q.y)), i)
        })
        .collect();
    match DelaunayTriangulation::<Indexed>::bulk_load(vertices) {
        Ok(tri) => {
            for e in tri.undirected_edges() {
                let [a, b] = e.vertices().map(|v| v.data().1);
                edges.push(length(a, b));
            }
        }
        // Unreachable for finite input in the unit square; all pairs is
        // still right, only slow.
        Err(_) => edges.extend(dense_edges(points)),
    }
    edges
}

/// A point for spade that remembers its index.
struct Indexed(Point2<f64>, usize);

impl HasPosition for Indexed {
    type Scalar = f64;
    fn position(&self) -> Point2<f64> {
        self.0
    }
}

/// The lower corner of the points' box and its larger side (1 when the box
/// is a point).
fn bounds(points: &[DVec2], ids: &[usize]) -> (DVec2, f64) {
    let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
    for &i in ids {
        lo = lo.min(points[i]);
        hi = hi.max(points[i]);
    }
    let span = (hi - lo).max_element();
    (lo, if span > 0.0 { span } else { 1.0 })
}

/// `ids` in order along their line, when they all lie on one: every point's
/// offset from the line through the two farthest-apart extremes is within
/// rounding (1e-12 of the span).
fn along_one_line(points: &[DVec2], ids: &[usize]) -> Option<Vec<usize>> {
    let (a, b) = (points[*ids.first()?], points[*ids.last()?]);
    let dir = (b - a).try_normalize()?;
    let (_, span) = bounds(points, ids);
    let on_line = ids
        .iter()
        .all(|&i| dir.perp_dot(points[i] - a).abs() <= 1e-12 * span);
    if !on_line {
        return None;
    }
    let mut along = ids.to_vec();
    along.sort_by(|&i, &j| dir.dot(points[i] - a).total_cmp(&dir.dot(points[j] - a)));
    Some(along)
}

/// Disjoint sets with path halving and union by size.
pub(crate) struct UnionFind {
    parent: Vec<usize>,
    size: Vec<usize>,
}

impl UnionFind {
    pub(crate) fn new(n: usize) -> Self {
        UnionFind {
            parent: (0..n).collect(),
            size: vec![1; n],
        }
    }

    pub(crate) fn find(&mut self, mut x: usize) -> usize {
        while self.parent[x] != x {
            self.parent[x] = self.parent[self.parent[x]];
            x = self.parent[x];
        }
        x
    }

    /// Joins the sets of `a` and `b`; false when they were already one.
    pub(crate) fn union(&mut self, a: usize, b: usize) -> bool {
        let (mut a, mut b) = (self.find(a), self.find(b));
        if a == b {
            return false;
        }
        if self.size[a] < self.size[b] {
            std::mem::swap(&mut a, &mut b);
        }
        self.parent[b] = a;
        self.size[a] += self.size[b];
        true
    }
}
