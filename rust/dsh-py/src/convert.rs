//! Conversions between Python objects and runtime values (parameters and stimuli).

use std::collections::BTreeMap;
use std::sync::Arc;

use dsh_core::{FloatArray, Opaque, Value};
use numpy::PyArrayMethods;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

/// Plain data becomes a traceable value; anything else travels as an opaque Python object.
pub fn to_value(obj: &Bound<'_, PyAny>) -> Value {
    if obj.is_none() {
        Value::Null
    } else if obj.is_instance_of::<PyBool>() {
        Value::Bool(obj.is_truthy().unwrap_or(false))
    } else if obj.is_instance_of::<PyInt>() {
        obj.extract::<i64>()
            .map_or_else(|_| opaque(obj), Value::Int)
    } else if obj.is_instance_of::<PyFloat>() {
        obj.extract::<f64>()
            .map_or_else(|_| opaque(obj), Value::Float)
    } else if let Ok(s) = obj.cast::<PyString>() {
        s.to_str()
            .map_or_else(|_| opaque(obj), |s| Value::Str(s.into()))
    } else if obj.is_exact_instance_of::<PyList>() || obj.is_exact_instance_of::<PyTuple>() {
        match obj.try_iter() {
            Ok(items) => Value::List(
                items
                    .flatten()
                    .map(|i| to_value(&i))
                    .collect::<Vec<_>>()
                    .into(),
            ),
            Err(_) => opaque(obj),
        }
    } else if let Ok(dict) = obj.cast_exact::<PyDict>() {
        let mut map = BTreeMap::new();
        for (k, v) in dict.iter() {
            match k.cast::<PyString>() {
                Ok(k) => map.insert(k.to_string(), to_value(&v)),
                Err(_) => return opaque(obj),
            };
        }
        Value::Map(Arc::new(map))
    } else if let Some(array) = float_array(obj) {
        Value::Array(Arc::new(array))
    } else {
        opaque(obj)
    }
}

/// A float64 numpy array of one or two dimensions (ranges, echo points) as the runtime's own
/// array: what a Python schema publishes, a Rust one reads, and the trace shows in full.
fn float_array(obj: &Bound<'_, PyAny>) -> Option<FloatArray> {
    let array = obj.cast::<numpy::PyArrayDyn<f64>>().ok()?;
    let array = array.try_readonly().ok()?;
    let view = array.as_array();
    (view.ndim() <= 2 && view.ndim() >= 1).then(|| FloatArray {
        shape: view.shape().to_vec(),
        data: view.iter().copied().collect(),
    })
}

fn opaque(obj: &Bound<'_, PyAny>) -> Value {
    let type_name = obj
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "object".into());
    Value::Opaque(Opaque {
        type_name: type_name.into(),
        object: Arc::new(obj.clone().unbind()),
    })
}

pub fn to_py<'py>(py: Python<'py>, value: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match value {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Int(i) => i.into_pyobject(py)?.into_any(),
        Value::Float(x) => PyFloat::new(py, *x).into_any(),
        Value::Str(s) => PyString::new(py, s).into_any(),
        Value::List(items) => {
            let list = PyList::empty(py);
            for item in items.iter() {
                list.append(to_py(py, item)?)?;
            }
            list.into_any()
        }
        Value::Map(map) => map_to_py(py, map)?.into_any(),
        // A fresh numpy array each read (a few dozen floats: the copy is cheaper than sharing
        // one mutable array between readers that might write to it).
        Value::Array(a) => {
            let array = numpy::ndarray::ArrayD::from_shape_vec(a.shape.clone(), a.data.clone())
                .map_err(|e| crate::errors::internal("a float array", e))?;
            numpy::IntoPyArray::into_pyarray(array, py).into_any()
        }
        Value::Opaque(o) => match o.object.downcast_ref::<Py<PyAny>>() {
            Some(obj) => obj.clone_ref(py).into_bound(py),
            None => PyString::new(py, &format!("<{}>", o.type_name)).into_any(),
        },
    })
}

pub fn map_to_py<'py>(
    py: Python<'py>,
    map: &BTreeMap<String, Value>,
) -> PyResult<Bound<'py, PyDict>> {
    let dict = PyDict::new(py);
    for (k, v) in map {
        dict.set_item(k, to_py(py, v)?)?;
    }
    Ok(dict)
}

/// Keyword arguments as runtime parameters, in a stable (sorted) order.
pub fn params(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<(String, Value)>> {
    let mut out = Vec::new();
    if let Some(kwargs) = kwargs {
        for (k, v) in kwargs.iter() {
            out.push((k.extract::<String>()?, to_value(&v)));
        }
    }
    out.sort_by(|a, b| a.0.cmp(&b.0));
    Ok(out)
}
