use glam::DVec2;

use super::h0::{UnionFind, spanning_edges};
use crate::frame::{Frame, Rect};

/// CC(X, r): the single-linkage clusters of a point set at radius r.
#[derive(Clone, Debug, PartialEq)]
pub struct Components {
    /// Each cluster as ascending indices into the input points, ordered by
    /// their smallest member.
    pub groups: Vec<Vec<usize>>,
}

impl Components {
    /// The clusters of `points` joined by edges of length ≤ `r`.
    pub fn at_radius(points: &[DVec2], r: f64) -> Self {
        let mut sets = UnionFind::new(points.len());
        for (i, j, _) in spanning_edges(points).into_iter().filter(|e| e.2 <= r) {
            sets.union(i, j);
        }
        let mut groups: Vec<Vec<usize>> = Vec::new();
        let mut slot = vec![usize::MAX; points.len()];
        for i in 0..points.len() {
            let root = sets.find(i);
            if slot[root] == usize::MAX {
                slot[root] = groups.len();
                groups.push(Vec::new());
            }
            groups[slot[root]].push(i);
        }
        Components { groups }
    }

    /// CC(X, r)_c: the cluster with the least Euclidean distance from `from`
    /// to any member; ties go to the earlier cluster.
    pub fn closest(&self, points: &[DVec2], from: DVec2) -> Option<&[usize]> {
        let dist = |g: &Vec<usize>| {
            g.iter()
                .map(|&i| points[i].distance(from))
                .fold(f64::INFINITY, f64::min)
        };
        self.groups
            .iter()
            .map(|g| (dist(g), g))
            .fold(
                None,
                |best: Option<(f64, &Vec<usize>)>, (d, g)| match best {
                    Some((bd, _)) if bd <= d => best,
                    _ => Some((d, g)),
                },
            )
            .map(|(_, g)| g.as_slice())
    }
}

/// Algorithm 2 (CRCCC): the circumscribed rectangle of `members` in `frame`,
/// the frame in which the path region is axis-aligned.
pub fn crccc(points: &[DVec2], members: &[usize], frame: &Frame) -> Option<Rect> {
    Rect::bounding(members.iter().map(|&i| frame.to_local(points[i])))
}
