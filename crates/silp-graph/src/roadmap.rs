//! The roadmap SILP plans on (paper Sec. IV-B, Eq. 4): one node per visited state of an
//! episode, edges between states closer than `d`.

use std::collections::HashMap;

use crate::adjacency::Graph;
use crate::astar::{astar, Path};
use crate::error::{GraphError, Result};

/// Default connection distance `d` (m): SILP+ (Luo et al., RAS 2023) connects visited
/// states whose end effectors are less than 0.15 m apart.
pub const DEFAULT_D: f64 = 0.15;

/// A graph on one episode's visited states, in trajectory order.
///
/// Edges:
/// - every consecutive pair `(t, t+1)` of the trajectory, whatever its length: the agent
///   actually made that transition ("trajectory edges");
/// - every other pair whose **end-effector** positions are less than `d` apart
///   ("proximity edges"). The metric is the end-effector Euclidean distance because the
///   paper's A* heuristic is computed on end-effector positions and SILP+'s 0.15 m
///   threshold is in task space.
///
/// The paper builds a directed graph; here each edge is usable both ways, since under
/// position control on a static scene a joint-space move can be undone by its opposite.
/// Edge cost is the end-effector distance, for which the A* heuristic (end-effector
/// distance to the goal) is admissible and consistent. Edge `{i, j}`, `i < j`, has id
/// `i·n + j`.
///
/// The graph is implicit: a node's neighbours are found when A* expands it, by a
/// brute-force scan of all `n` states. Random-action Task 2 episodes connect 20–65 % of all
/// pairs at `d` = 0.15 m while A* expands only a handful of nodes, so building the edge list
/// up front costs far more than the search. Measured on one random Task 2 episode
/// (`benches/plan.rs`, group `roadmap_search`, edge list + A* vs implicit A*): at 100 / 300
/// / 500 states, brute-force edge list 60 µs / 0.75 ms / 2.0 ms, sort-and-sweep along x
/// 23 µs / 0.74 ms / 2.2 ms, implicit 1.2 / 7.2 / 3.3 µs.
#[derive(Clone, Debug)]
pub struct Roadmap {
    ee: Vec<[f64; 3]>,
    d: f64,
}

/// Checks `d` is positive and finite.
pub(crate) fn check_distance(d: f64) -> Result<()> {
    if d.is_finite() && d > 0.0 {
        Ok(())
    } else {
        Err(GraphError::InvalidDistance { d })
    }
}

#[inline]
fn dist2(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    let (x, y, z) = (a[0] - b[0], a[1] - b[1], a[2] - b[2]);
    x * x + y * y + z * z
}

impl Roadmap {
    /// The roadmap on end-effector positions `ee` (one per visited state, in trajectory
    /// order). Errors when `d` is not positive and finite or a position is not finite
    /// (row = index into `ee`, col 3..6). `O(n)`: edges are found during the search.
    pub fn build(ee: &[[f64; 3]], d: f64) -> Result<Self> {
        check_distance(d)?;
        for (row, p) in ee.iter().enumerate() {
            if let Some(k) = p.iter().position(|v| !v.is_finite()) {
                return Err(GraphError::NonFiniteState {
                    row,
                    col: 3 + k,
                    value: p[k],
                });
            }
        }
        Ok(Self { ee: ee.to_vec(), d })
    }

    /// Number of nodes (visited states).
    pub fn len(&self) -> usize {
        self.ee.len()
    }
    /// Whether the roadmap has no nodes.
    pub fn is_empty(&self) -> bool {
        self.ee.is_empty()
    }
    /// The connection distance `d` (m).
    pub fn d(&self) -> f64 {
        self.d
    }
    /// End-effector position of node `i`.
    pub fn ee(&self, i: usize) -> Option<&[f64; 3]> {
        self.ee.get(i)
    }

    /// Whether `{i, j}` is an edge (a trajectory edge, or a proximity edge closer than `d`).
    pub fn has_edge(&self, i: usize, j: usize) -> bool {
        match (self.ee.get(i), self.ee.get(j)) {
            (Some(a), Some(b)) => i != j && (i.abs_diff(j) == 1 || dist2(a, b) < self.d * self.d),
            _ => false,
        }
    }

    /// Whether `{i, j}` is a trajectory edge (a transition the agent made).
    pub fn is_trajectory_edge(&self, i: usize, j: usize) -> bool {
        i.abs_diff(j) == 1 && i.max(j) < self.ee.len()
    }

    /// The id of edge `{i, j}` (`min·n + max`), whether or not it exists.
    pub fn edge_id(&self, i: usize, j: usize) -> usize {
        i.min(j) * self.ee.len() + i.max(j)
    }

    /// Every edge `(i, j, cost)`, `i < j`, in `(i, j)` order. `O(n²)`.
    pub fn edges(&self) -> impl Iterator<Item = (usize, usize, f64)> + '_ {
        let n = self.ee.len();
        (0..n).flat_map(move |i| {
            (i + 1..n)
                .filter(move |&j| self.has_edge(i, j))
                .map(move |j| (i, j, dist2(&self.ee[i], &self.ee[j]).sqrt()))
        })
    }

    /// Number of edges of both kinds. `O(n²)`.
    pub fn edge_count(&self) -> usize {
        self.edges().count()
    }

    /// A* from `start` to `goal` with the end-effector distance to `goal` as heuristic.
    /// `None` when either node is out of range or `goal` is unreachable (never, for nodes of
    /// one trajectory: the trajectory edges connect them).
    pub fn shortest_path(&self, start: usize, goal: usize) -> Option<Path> {
        let g = *self.ee.get(goal)?;
        astar(
            self,
            start,
            |u| u == goal,
            |u| dist2(&self.ee[u], &g).sqrt(),
        )
    }

    /// A* from `start` to `goal` that only trusts proximity edges `valid` accepts, checked
    /// lazily (Lazy PRM, Bohlin & Kavraki, ICRA 2000): search, check the unchecked
    /// proximity edges on the path found, drop those that fail, and search again until a
    /// path uses only accepted edges. `valid(i, j)` is called at most once per edge;
    /// trajectory edges are never checked. The result is a shortest path of the graph
    /// without the rejected edges, the same cost an eager check of every edge would give.
    pub fn shortest_path_checked(
        &self,
        start: usize,
        goal: usize,
        mut valid: impl FnMut(usize, usize) -> bool,
    ) -> (Option<Path>, LazyStats) {
        let mut stats = LazyStats::default();
        let Some(&g) = self.ee.get(goal) else {
            return (None, stats);
        };
        let mut verdicts: HashMap<usize, bool> = HashMap::new();
        loop {
            stats.searches += 1;
            let masked = Masked {
                map: self,
                verdicts: &verdicts,
            };
            let Some(path) = astar(
                &masked,
                start,
                |u| u == goal,
                |u| dist2(&self.ee[u], &g).sqrt(),
            ) else {
                return (None, stats);
            };
            stats.expanded += path.expanded;
            let mut clean = true;
            for w in path.nodes.windows(2) {
                let (i, j) = (w[0], w[1]);
                if self.is_trajectory_edge(i, j) {
                    continue;
                }
                let id = self.edge_id(i, j);
                if verdicts.contains_key(&id) {
                    continue;
                }
                stats.checked += 1;
                let ok = valid(i, j);
                verdicts.insert(id, ok);
                if !ok {
                    stats.rejected += 1;
                    clean = false;
                }
            }
            if clean {
                return (Some(path), stats);
            }
        }
    }
}

impl Graph for Roadmap {
    fn node_count(&self) -> usize {
        self.ee.len()
    }
    #[inline]
    fn for_each_neighbor<F: FnMut(usize, f64, usize)>(&self, node: usize, mut f: F) {
        let Some(a) = self.ee.get(node) else {
            return;
        };
        let n = self.ee.len();
        let d2 = self.d * self.d;
        for (v, b) in self.ee.iter().enumerate() {
            let q = dist2(a, b);
            if v != node && (q < d2 || v.abs_diff(node) == 1) {
                f(v, q.sqrt(), node.min(v) * n + node.max(v));
            }
        }
    }
}

/// Counts of a lazily checked search.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LazyStats {
    /// A* searches run.
    pub searches: usize,
    /// Proximity edges checked.
    pub checked: usize,
    /// Proximity edges rejected.
    pub rejected: usize,
    /// Nodes expanded, summed over the searches.
    pub expanded: usize,
}

/// The roadmap without the edges a check rejected.
struct Masked<'a> {
    map: &'a Roadmap,
    verdicts: &'a HashMap<usize, bool>,
}

impl Graph for Masked<'_> {
    fn node_count(&self) -> usize {
        self.map.len()
    }
    #[inline]
    fn for_each_neighbor<F: FnMut(usize, f64, usize)>(&self, node: usize, mut f: F) {
        let skip = !self.verdicts.is_empty();
        self.map.for_each_neighbor(node, |v, c, id| {
            if !(skip && self.verdicts.get(&id) == Some(&false)) {
                f(v, c, id);
            }
        });
    }
}
