//! The grid searches of navigate's planner (`dsh.behaviors.planner.GridPlanner`, which keeps
//! the occupancy grids): weighted A* over the blocked cells, the cells of a straight line,
//! and the pruning of a route to the waypoints that see each other. Pure functions over a
//! row-major grid of booleans (true: blocked).

use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// A cell: (row, column).
pub type Cell = (i64, i64);

/// Weighted A*: the heuristic counts a little more than the cost so far, which expands far
/// fewer cells on open floors; the route is pruned to straight lines afterwards, which
/// removes most of the (bounded, at most 30%) detour this allows.
pub const GREED: f64 = 1.3;

/// A row-major grid of blocked cells.
#[derive(Clone, Copy, Debug)]
pub struct Grid<'a> {
    pub blocked: &'a [bool],
    pub rows: usize,
    pub cols: usize,
}

impl Grid<'_> {
    pub fn inside(&self, (r, c): Cell) -> bool {
        r >= 0 && c >= 0 && (r as usize) < self.rows && (c as usize) < self.cols
    }

    /// Whether `cell` (inside the grid) is blocked.
    pub fn is_blocked(&self, (r, c): Cell) -> bool {
        self.blocked[r as usize * self.cols + c as usize]
    }
}

/// One entry of the frontier, ordered as Python's heap of (f, cost, cell) tuples, smallest
/// first (so that the search expands cells in the reference's order).
#[derive(PartialEq)]
struct Entry(f64, f64, usize);

impl Eq for Entry {}

impl Ord for Entry {
    fn cmp(&self, other: &Entry) -> Ordering {
        (other.0.total_cmp(&self.0))
            .then_with(|| other.1.total_cmp(&self.1))
            .then_with(|| other.2.cmp(&self.2))
    }
}

impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Entry) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// The cells from `start` to `goal` (both free and inside), 8-connected with no corner
/// cutting (a diagonal needs both side cells free); None when no route exists.
pub fn astar(grid: Grid<'_>, start: Cell, goal: Cell) -> Option<Vec<Cell>> {
    // Cells as flat indices into a padded grid whose border is blocked: neighbours need no
    // bounds checks.
    let width = grid.cols + 2;
    let mut wall = vec![true; (grid.rows + 2) * width];
    for r in 0..grid.rows {
        let row = &grid.blocked[r * grid.cols..(r + 1) * grid.cols];
        wall[(r + 1) * width + 1..(r + 1) * width + 1 + grid.cols].copy_from_slice(row);
    }
    let w = width as isize;
    let sqrt2 = std::f64::consts::SQRT_2;
    let steps: [(isize, f64, isize, isize); 8] = [
        (-w, 1.0, 0, 0),
        (w, 1.0, 0, 0),
        (-1, 1.0, 0, 0),
        (1, 1.0, 0, 0),
        (-w - 1, sqrt2, -w, -1),
        (-w + 1, sqrt2, -w, 1),
        (w - 1, sqrt2, w, -1),
        (w + 1, sqrt2, w, 1),
    ];
    let (gr, gc) = goal;
    let h = |i: usize| {
        let dr = ((i / width) as i64 - 1 - gr).abs() as f64;
        let dc = ((i % width) as i64 - 1 - gc).abs() as f64;
        (dr + dc) + (sqrt2 - 2.0) * dr.min(dc)
    };
    let flat = |(r, c): Cell| (r as usize + 1) * width + c as usize + 1;
    let (s, g) = (flat(start), flat(goal));
    let mut best = vec![f64::INFINITY; wall.len()];
    let mut came = vec![usize::MAX; wall.len()];
    best[s] = 0.0;
    let mut frontier = BinaryHeap::from([Entry(h(s), 0.0, s)]);
    while let Some(Entry(_, cost, cell)) = frontier.pop() {
        if cell == g {
            let mut path = vec![cell];
            while came[*path.last()?] != usize::MAX {
                path.push(came[*path.last()?]);
            }
            let cell_of = |i: usize| ((i / width) as i64 - 1, (i % width) as i64 - 1);
            return Some(path.into_iter().rev().map(cell_of).collect());
        }
        if cost > best[cell] {
            continue;
        }
        for (step, weight, side_a, side_b) in steps {
            let n = cell.wrapping_add_signed(step);
            let cut = side_a != 0
                && (wall[cell.wrapping_add_signed(side_a)]
                    || wall[cell.wrapping_add_signed(side_b)]);
            if wall[n] || cut {
                continue;
            }
            let new = cost + weight;
            if new < best[n] {
                (best[n], came[n]) = (new, cell);
                frontier.push(Entry(new + GREED * h(n), new, n));
            }
        }
    }
    None
}

/// The cells on the straight line from `a` to `b`: numpy's rounding (half to even) of a
/// linspace of twice the longer side's cells and one.
pub fn line_cells(a: Cell, b: Cell) -> Vec<Cell> {
    let n = ((b.0 - a.0).abs().max((b.1 - a.1).abs()) * 2 + 1) as usize;
    let axis = |from: i64, to: i64| {
        let (from, to) = (from as f64, to as f64);
        let step = (to - from) / (n - 1).max(1) as f64;
        move |i: usize| {
            let x = if n > 1 && i == n - 1 {
                to
            } else {
                i as f64 * step + from
            };
            x.round_ties_even() as i64
        }
    };
    let (rows, cols) = (axis(a.0, b.0), axis(a.1, b.1));
    (0..n).map(|i| (rows(i), cols(i))).collect()
}

/// Whether no cell on the line from `a` to `b` is blocked (both inside the grid).
pub fn visible(grid: Grid<'_>, a: Cell, b: Cell) -> bool {
    !line_cells(a, b).into_iter().any(|c| grid.is_blocked(c))
}

/// Whether the straight way from `a` to `b` is free, the cells within one of `a` aside (the
/// robot may stand in a wall's band); false when either lies outside the grid.
pub fn clear_line(grid: Grid<'_>, a: Cell, b: Cell) -> bool {
    if !(grid.inside(a) && grid.inside(b)) {
        return false;
    }
    let away = |(r, c): &Cell| (r - a.0).abs().max((c - a.1).abs()) > 1;
    !line_cells(a, b)
        .iter()
        .filter(|c| away(c))
        .any(|&c| grid.is_blocked(c))
}

/// The route's cells where the straight line from the last kept one stops being free.
pub fn prune(grid: Grid<'_>, cells: &[Cell]) -> Vec<Cell> {
    let Some(&first) = cells.first() else {
        return vec![];
    };
    let mut kept = vec![first];
    let mut i = 0;
    while i + 1 < cells.len() {
        let mut j = i + 1;
        while j + 1 < cells.len() && visible(grid, cells[i], cells[j + 1]) {
            j += 1;
        }
        kept.push(cells[j]);
        i = j;
    }
    kept
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 5 x 7 grid with a wall down column 3, open at the bottom row.
    fn walled() -> Vec<bool> {
        let mut g = vec![false; 5 * 7];
        for r in 0..4 {
            g[r * 7 + 3] = true;
        }
        g
    }

    #[test]
    fn astar_goes_round_a_wall_and_prune_keeps_the_corners() {
        let blocked = walled();
        let grid = Grid {
            blocked: &blocked,
            rows: 5,
            cols: 7,
        };
        let path = astar(grid, (0, 0), (0, 6)).expect("a route under the wall");
        assert_eq!(path.first(), Some(&(0, 0)));
        assert_eq!(path.last(), Some(&(0, 6)));
        assert!(path.iter().all(|&c| !grid.is_blocked(c)));
        assert!(path.contains(&(4, 3)), "through the gap: {path:?}");
        // Each step is to a neighbour.
        assert!(
            path.windows(2)
                .all(|w| (w[0].0 - w[1].0).abs() <= 1 && (w[0].1 - w[1].1).abs() <= 1)
        );
        let kept = prune(grid, &path);
        assert!(kept.len() < path.len() && kept.len() >= 3, "{kept:?}");
        assert!(kept.windows(2).all(|w| visible(grid, w[0], w[1])));
        // Closed off: no route.
        let mut closed = blocked.clone();
        closed[4 * 7 + 3] = true;
        let grid = Grid {
            blocked: &closed,
            rows: 5,
            cols: 7,
        };
        assert_eq!(astar(grid, (0, 0), (0, 6)), None);
    }

    #[test]
    fn a_line_crosses_the_cells_between_its_ends() {
        assert_eq!(line_cells((0, 0), (0, 0)), vec![(0, 0)]);
        let cells = line_cells((0, 0), (2, 4));
        assert_eq!(cells.len(), 9);
        assert_eq!((cells[0], cells[8]), ((0, 0), (2, 4)));
        // Half-way rounds to even, as numpy does: rows 0.25, 0.5, 0.75 -> 0, 0, 1; columns
        // 0.5, 1.0, 1.5 -> 0, 1, 2.
        assert_eq!(&cells[1..4], &[(0, 0), (0, 1), (1, 2)]);
        let blocked = walled();
        let grid = Grid {
            blocked: &blocked,
            rows: 5,
            cols: 7,
        };
        assert!(!clear_line(grid, (0, 0), (0, 6)));
        assert!(
            clear_line(grid, (0, 2), (0, 3)),
            "the cells next to the start aside"
        );
        assert!(!clear_line(grid, (0, 0), (0, 9)), "outside the grid");
    }
}
