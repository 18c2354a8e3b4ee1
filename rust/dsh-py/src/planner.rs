//! The grid searches of navigate's planner (`dsh-schemas`' `planner.rs`) over the occupancy
//! grids that `dsh.behaviors.planner.GridPlanner` keeps as numpy arrays.

use dsh_schemas::planner::{self, Cell, Grid};
use numpy::{PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::errors;

/// The grid's cells, row-major (a copy only when numpy's are not laid out so).
fn cells(blocked: &PyReadonlyArray2<'_, bool>) -> (Vec<bool>, usize, usize) {
    let shape = blocked.shape();
    let data = match blocked.as_slice() {
        Ok(s) => s.to_vec(),
        Err(_) => blocked.as_array().iter().copied().collect(),
    };
    (data, shape[0], shape[1])
}

fn check(grid: &Grid<'_>, what: &str, cell: Cell) -> PyResult<()> {
    if grid.inside(cell) {
        Ok(())
    } else {
        Err(errors::invalid(format!(
            "the {what} cell {cell:?} is outside the {} x {} grid",
            grid.rows, grid.cols
        )))
    }
}

/// A* from `start` to `goal` over `blocked`: the route's cells, or None.
#[pyfunction]
fn plan_astar(
    py: Python<'_>,
    blocked: PyReadonlyArray2<'_, bool>,
    start: Cell,
    goal: Cell,
) -> PyResult<Option<Vec<Cell>>> {
    let (data, rows, cols) = cells(&blocked);
    let grid = Grid {
        blocked: &data,
        rows,
        cols,
    };
    check(&grid, "start", start)?;
    check(&grid, "goal", goal)?;
    Ok(py.detach(|| planner::astar(grid, start, goal)))
}

/// The route `route` pruned to the cells that see each other.
#[pyfunction]
fn plan_prune(blocked: PyReadonlyArray2<'_, bool>, route: Vec<Cell>) -> PyResult<Vec<Cell>> {
    let (data, rows, cols) = cells(&blocked);
    let grid = Grid {
        blocked: &data,
        rows,
        cols,
    };
    for &c in &route {
        check(&grid, "route's", c)?;
    }
    Ok(planner::prune(grid, &route))
}

/// Whether the line from `a` to `b` is free, the cells next to `a` aside.
#[pyfunction]
fn plan_clear_line(blocked: PyReadonlyArray2<'_, bool>, a: Cell, b: Cell) -> bool {
    let shape = blocked.shape();
    let grid = |data: &[bool]| {
        planner::clear_line(
            Grid {
                blocked: data,
                rows: shape[0],
                cols: shape[1],
            },
            a,
            b,
        )
    };
    match blocked.as_slice() {
        Ok(s) => grid(s),
        Err(_) => grid(&cells(&blocked).0),
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(plan_astar, m)?)?;
    m.add_function(wrap_pyfunction!(plan_prune, m)?)?;
    m.add_function(wrap_pyfunction!(plan_clear_line, m)?)?;
    Ok(())
}
