//! Shortest paths: A* (Hart, Nilsson, Raphael 1968), the paper's local planner (Sec. IV-B),
//! and a plain array Dijkstra that the tests hold it against.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use crate::adjacency::Graph;

/// A path found by a search: the nodes from start to goal, the edge ids between them
/// (`edges.len() == nodes.len() - 1`), and the summed edge cost.
#[derive(Clone, Debug, PartialEq)]
pub struct Path {
    /// Nodes from the start to the goal, both included.
    pub nodes: Vec<usize>,
    /// Edge ids walked, as reported by [`Graph::for_each_neighbor`].
    pub edges: Vec<usize>,
    /// Sum of the edge costs.
    pub cost: f64,
    /// Nodes expanded by the search (popped and closed).
    pub expanded: usize,
}

#[derive(Clone, Copy, Debug)]
struct Open {
    f: f64,
    g: f64,
    node: usize,
}

impl PartialEq for Open {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}
impl Eq for Open {}
impl PartialOrd for Open {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Open {
    /// Max-heap order: smallest `f` first, then the larger `g` (deeper node), then the
    /// smaller node index, so the search is deterministic.
    fn cmp(&self, o: &Self) -> Ordering {
        o.f.total_cmp(&self.f)
            .then(self.g.total_cmp(&o.g))
            .then(o.node.cmp(&self.node))
    }
}

/// A* from `start` to the first node for which `is_goal` holds.
///
/// `heuristic(n)` must not overestimate the cost from `n` to the nearest goal (admissible)
/// for the result to be a shortest path; with a consistent heuristic (`h(n) <= c(n, m) +
/// h(m)`) every node is expanded at most once, which is what this implementation assumes
/// (closed nodes are not reopened). The roadmap's end-effector distance to the goal and the
/// PRM's joint distance to the nearest goal configuration are both consistent for their
/// Euclidean edge costs. Returns `None` when no goal is reachable or `start` is out of range.
pub fn astar<G, P, H>(graph: &G, start: usize, is_goal: P, heuristic: H) -> Option<Path>
where
    G: Graph + ?Sized,
    P: Fn(usize) -> bool,
    H: Fn(usize) -> f64,
{
    let n = graph.node_count();
    if start >= n {
        return None;
    }
    let mut g = vec![f64::INFINITY; n];
    let mut parent = vec![(usize::MAX, usize::MAX); n];
    let mut closed = vec![false; n];
    let mut open = BinaryHeap::new();
    g[start] = 0.0;
    open.push(Open {
        f: heuristic(start),
        g: 0.0,
        node: start,
    });
    let mut expanded = 0usize;
    while let Some(Open { g: gu, node: u, .. }) = open.pop() {
        if closed[u] {
            continue;
        }
        closed[u] = true;
        expanded += 1;
        if is_goal(u) {
            return Some(unwind(&parent, start, u, gu, expanded));
        }
        graph.for_each_neighbor(u, |v, c, id| {
            if v >= n || closed[v] {
                return;
            }
            let gv = gu + c;
            if gv < g[v] {
                g[v] = gv;
                parent[v] = (u, id);
                open.push(Open {
                    f: gv + heuristic(v),
                    g: gv,
                    node: v,
                });
            }
        });
    }
    None
}

fn unwind(
    parent: &[(usize, usize)],
    start: usize,
    goal: usize,
    cost: f64,
    expanded: usize,
) -> Path {
    let mut nodes = vec![goal];
    let mut edges = Vec::new();
    let mut cur = goal;
    while cur != start {
        let (p, id) = parent[cur];
        nodes.push(p);
        edges.push(id);
        cur = p;
    }
    nodes.reverse();
    edges.reverse();
    Path {
        nodes,
        edges,
        cost,
        expanded,
    }
}

/// Dijkstra's shortest path from `start` to `goal` in `O(n^2 + edges)` with a plain array
/// (no heap): the slow, obviously-correct reference the tests compare [`astar`] with.
/// Returns `None` when `goal` is unreachable or either node is out of range.
pub fn dijkstra<G: Graph + ?Sized>(graph: &G, start: usize, goal: usize) -> Option<Path> {
    let n = graph.node_count();
    if start >= n || goal >= n {
        return None;
    }
    let mut dist = vec![f64::INFINITY; n];
    let mut parent = vec![(usize::MAX, usize::MAX); n];
    let mut done = vec![false; n];
    dist[start] = 0.0;
    let mut expanded = 0usize;
    loop {
        let mut u = usize::MAX;
        for k in 0..n {
            if !done[k] && dist[k].is_finite() && (u == usize::MAX || dist[k] < dist[u]) {
                u = k;
            }
        }
        if u == usize::MAX {
            return None;
        }
        done[u] = true;
        expanded += 1;
        if u == goal {
            return Some(unwind(&parent, start, goal, dist[goal], expanded));
        }
        let du = dist[u];
        graph.for_each_neighbor(u, |v, c, id| {
            if v < n && !done[v] && du + c < dist[v] {
                dist[v] = du + c;
                parent[v] = (u, id);
            }
        });
    }
}
