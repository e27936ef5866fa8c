//! `rphis`' beam: the nodes of a layer it expands, the likeliest first,
//! one of each push before a second copy of any.

use super::*;

/// [`PhisSearch::push_kind`]'s key.
type PushKind<'a> = (
    Option<usize>,
    Option<Primitive>,
    Option<&'a [usize]>,
    Option<Direction>,
);

impl PhisSearch<'_> {
    /// A node below which no plan is wanted: while the fallback is the
    /// answer, past its depth, a plan with the clearance would cost more
    /// than one extra push.
    pub(super) fn too_deep(&self, depth: usize) -> bool {
        self.solved()
            .is_some_and(|f| f.rating.tier == Tier::Fallback && depth > f.rating.pushes)
    }

    /// What node `n`'s last push does, whatever its margins: its parent,
    /// primitive, group and direction.
    pub(super) fn push_kind(&self, n: usize) -> PushKind<'_> {
        let node = &self.nodes[n];
        let a = node.action.as_ref();
        (
            node.parent,
            a.map(|a| a.primitive),
            a.map(|a| a.objects.as_slice()),
            a.and_then(|a| a.direction),
        )
    }

    /// The nodes of a layer a robust search expands: at most
    /// [`Model::beam`], the likeliest first, then those with the fewest
    /// blockers, then the cheapest, one of each [`PhisSearch::push_kind`]
    /// before a second of any. Cutting a layer makes the search
    /// incomplete, so it counts as a budget.
    pub(super) fn beam(&mut self, mut open: Vec<usize>) -> Vec<usize> {
        if open.len() <= self.model.beam {
            return open;
        }
        let key = |n: &Node| {
            let [a, b, c] = n.progress;
            [-n.belief.alive_share(), a, b, c, n.cost]
        };
        open.sort_by(|&x, &y| {
            let (kx, ky) = (key(&self.nodes[x]), key(&self.nodes[y]));
            kx.iter()
                .zip(&ky)
                .map(|(a, b)| a.total_cmp(b))
                .find(|o| o.is_ne())
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        // The margin copies of a push leave states a few millimetres
        // apart and rank alike, and would fill the beam with one push: each
        // parent's push of a group in a direction gets a place before any
        // gets a second.
        let mut kinds = Vec::new();
        let (first, rest): (Vec<usize>, Vec<usize>) = open.into_iter().partition(|&n| {
            let kind = self.push_kind(n);
            let new = !kinds.contains(&kind);
            if new {
                kinds.push(kind);
            }
            new
        });
        open = first.into_iter().chain(rest).collect();
        open.truncate(self.model.beam);
        self.budget_hit = true;
        open
    }
}

#[cfg(test)]
mod tests {
    use super::super::fixtures::noisy;
    use super::*;
    use crate::analysis::TopologyParams;
    use crate::scene::toy_scene;
    #[test]
    fn the_beam_takes_one_of_each_push_before_a_second_copy_of_any() {
        let s = toy_scene([0.5, 0.3], &[[0.2, 0.32], [0.3, 0.2]]);
        let mut settings = noisy();
        settings.robust.particles = 2;
        let mut search = PhisSearch::robust(&s, settings);
        let c = s.config();
        let an = Analysis::new(&s, &c, &TopologyParams::default());
        let pushes = crate::planner::candidate_actions(&s, &c, &an, PrimitiveSet::Plus);
        let other = pushes
            .iter()
            .position(|a| (a.primitive, &a.objects) != (pushes[0].primitive, &pushes[0].objects))
            .expect("two kinds of push");
        // Copies of the first push, all cheaper than the other kind of push.
        let beam = search.model.beam;
        let mut open = Vec::new();
        for (i, a) in std::iter::repeat_n(&pushes[0], beam)
            .chain([&pushes[other]])
            .enumerate()
        {
            let mut child = search.nodes[0].clone();
            child.parent = Some(0);
            child.depth = 1;
            child.cost = i as f64;
            child.action = Some(a.clone());
            open.push(search.nodes.len());
            search.nodes.push(child);
        }
        let kept = search.beam(open.clone());
        assert_eq!(kept.len(), beam);
        assert!(kept.contains(&open[beam]), "{kept:?} of {open:?}");
        assert_eq!(kept[0], open[0]);
    }
}
