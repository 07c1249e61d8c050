//! Weighted undirected graphs: the [`Graph`] view the searches run on, and a compressed
//! adjacency ([`Adjacency`]) that the PRM stores (SILP's [`crate::Roadmap`] is implicit).

/// A weighted graph as the searches see it: nodes `0..node_count()`, each with outgoing
/// edges `(neighbour, cost, edge id)`. Costs must be non-negative and finite.
pub trait Graph {
    /// Number of nodes.
    fn node_count(&self) -> usize;
    /// Calls `f(neighbour, cost, edge_id)` for every edge leaving `node`. Edge ids identify
    /// an undirected edge (both directions share it); they are what [`crate::Path::edges`]
    /// reports.
    fn for_each_neighbor<F: FnMut(usize, f64, usize)>(&self, node: usize, f: F);
}

/// An undirected weighted graph in compressed-row form: each edge `{i, j}` is stored in
/// both rows and carries one id (its position in the edge list it was built from).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Adjacency {
    offsets: Vec<usize>,
    targets: Vec<usize>,
    costs: Vec<f64>,
    ids: Vec<usize>,
    edges: Vec<(usize, usize, f64)>,
}

impl Adjacency {
    /// Builds the graph on `n` nodes from undirected edges `(i, j, cost)`. Edge `k` of the
    /// list gets id `k`. Edges naming a node `>= n` are left out of the rows (their id stays
    /// unused); a self-loop appears twice in its row. Runs in `O(n + edges)`.
    pub fn from_edges(n: usize, edges: &[(usize, usize, f64)]) -> Self {
        let inside = |&(i, j, _): &(usize, usize, f64)| i < n && j < n;
        let mut offsets = vec![0usize; n + 1];
        for e in edges.iter().filter(|e| inside(e)) {
            offsets[e.0 + 1] += 1;
            offsets[e.1 + 1] += 1;
        }
        for k in 0..n {
            offsets[k + 1] += offsets[k];
        }
        let total = offsets[n];
        let mut fill = offsets.clone();
        let mut targets = vec![0usize; total];
        let mut costs = vec![0.0; total];
        let mut ids = vec![0usize; total];
        for (id, e) in edges.iter().enumerate().filter(|(_, e)| inside(e)) {
            let (i, j, c) = *e;
            for (from, to) in [(i, j), (j, i)] {
                let p = fill[from];
                targets[p] = to;
                costs[p] = c;
                ids[p] = id;
                fill[from] += 1;
            }
        }
        Self {
            offsets,
            targets,
            costs,
            ids,
            edges: edges.to_vec(),
        }
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// Whether the graph has no nodes.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Number of undirected edges (the length of the list it was built from).
    pub fn edge_count(&self) -> usize {
        self.edges.len()
    }

    /// Edge `id` as `(i, j, cost)`, if it exists.
    pub fn edge(&self, id: usize) -> Option<(usize, usize, f64)> {
        self.edges.get(id).copied()
    }

    /// Every edge `(i, j, cost)` in id order.
    pub fn edges(&self) -> impl Iterator<Item = (usize, usize, f64)> + '_ {
        self.edges.iter().copied()
    }

    /// The edges leaving `node` as `(neighbour, cost, edge id)`; empty for a node out of
    /// range.
    pub fn neighbors(&self, node: usize) -> impl Iterator<Item = (usize, f64, usize)> + '_ {
        let (lo, hi) = match (self.offsets.get(node), self.offsets.get(node + 1)) {
            (Some(&lo), Some(&hi)) => (lo, hi),
            _ => (0, 0),
        };
        (lo..hi).map(move |p| (self.targets[p], self.costs[p], self.ids[p]))
    }

    /// Degree of `node` (0 when out of range).
    pub fn degree(&self, node: usize) -> usize {
        match (self.offsets.get(node), self.offsets.get(node + 1)) {
            (Some(&lo), Some(&hi)) => hi - lo,
            _ => 0,
        }
    }
}

impl Graph for Adjacency {
    fn node_count(&self) -> usize {
        self.len()
    }
    #[inline]
    fn for_each_neighbor<F: FnMut(usize, f64, usize)>(&self, node: usize, mut f: F) {
        for (j, c, id) in self.neighbors(node) {
            f(j, c, id);
        }
    }
}
