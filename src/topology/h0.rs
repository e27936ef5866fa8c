use glam::DVec2;
use spade::{DelaunayTriangulation, Point2, Triangulation};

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
        delaunay_edges(points).unwrap_or_else(|| dense_edges(points))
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

fn dense_edges(points: &[DVec2]) -> Vec<Edge> {
    let mut edges = Vec::with_capacity(points.len() * points.len().saturating_sub(1) / 2);
    for i in 0..points.len() {
        for j in i + 1..points.len() {
            edges.push((i, j, points[i].distance(points[j])));
        }
    }
    edges
}

/// Delaunay edges, with exact duplicates tied to their first copy at length 0.
/// `None` when spade refuses a coordinate, so the caller falls back to all pairs.
fn delaunay_edges(points: &[DVec2]) -> Option<Vec<Edge>> {
    let mut tri: DelaunayTriangulation<Point2<f64>> = DelaunayTriangulation::new();
    let mut owner: Vec<usize> = Vec::new();
    let mut edges = Vec::new();
    for (i, p) in points.iter().enumerate() {
        let v = tri.insert(Point2::new(p.x, p.y)).ok()?.index();
        if v < owner.len() {
            edges.push((owner[v], i, 0.0));
        } else {
            owner.push(i);
        }
    }
    for e in tri.undirected_edges() {
        let [a, b] = e.vertices().map(|v| owner[v.fix().index()]);
        let (i, j) = (a.min(b), a.max(b));
        edges.push((i, j, points[i].distance(points[j])));
    }
    Some(edges)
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
