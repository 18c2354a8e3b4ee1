//! Test schemas built from closures.
#![allow(dead_code)]

use std::sync::Arc;
use std::time::Duration;

use dsh_core::*;

type Body = dyn Fn(&Context) -> CallbackResult<()> + Send + Sync;
type Pre = dyn Fn(&Context) -> CallbackResult<bool> + Send + Sync;
type Arb = dyn Fn(&Context, &Conflict) -> CallbackResult<Decision> + Send + Sync;

/// A schema whose callbacks are closures.
#[derive(Default)]
pub struct FnSchema {
    pub body: Option<Box<Body>>,
    pub pre: Option<Box<Pre>>,
    pub arb: Option<Box<Arb>>,
    pub on_deactivate: Option<Box<Body>>,
}

impl FnSchema {
    pub fn body(f: impl Fn(&Context) -> CallbackResult<()> + Send + Sync + 'static) -> FnSchema {
        FnSchema {
            body: Some(Box::new(f)),
            ..Default::default()
        }
    }
    pub fn with_pre(
        mut self,
        f: impl Fn(&Context) -> CallbackResult<bool> + Send + Sync + 'static,
    ) -> Self {
        self.pre = Some(Box::new(f));
        self
    }
    pub fn with_arb(
        mut self,
        f: impl Fn(&Context, &Conflict) -> CallbackResult<Decision> + Send + Sync + 'static,
    ) -> Self {
        self.arb = Some(Box::new(f));
        self
    }
    pub fn with_deactivate(
        mut self,
        f: impl Fn(&Context) -> CallbackResult<()> + Send + Sync + 'static,
    ) -> Self {
        self.on_deactivate = Some(Box::new(f));
        self
    }
}

impl Schema for FnSchema {
    fn iteration(&self, cx: &Context) -> CallbackResult<()> {
        self.body.as_ref().map_or(Ok(()), |f| f(cx))
    }
    fn precondition(&self, cx: &Context) -> CallbackResult<bool> {
        self.pre.as_ref().map_or(Ok(true), |f| f(cx))
    }
    fn arbitrate(&self, cx: &Context, c: &Conflict) -> CallbackResult<Decision> {
        self.arb
            .as_ref()
            .map_or(Ok(Decision::Default), |f| f(cx, c))
    }
    fn on_deactivate(&self, cx: &Context) -> CallbackResult<()> {
        self.on_deactivate.as_ref().map_or(Ok(()), |f| f(cx))
    }
}

pub fn ms(n: u64) -> Duration {
    Duration::from_millis(n)
}

pub fn virtual_rt(ex: Executor) -> Runtime {
    Runtime::with_executor(ClockKind::Virtual, ex, 0, Arc::new(NoHost))
}

/// Makes each listed test (a `fn(Executor)`) a test under each executor: `lanes::name` and
/// `threads::name`.
#[macro_export]
macro_rules! under_both_executors {
    ($($name:ident),* $(,)?) => {
        mod lanes {
            $( #[test] fn $name() { super::$name(dsh_core::Executor::Lanes) } )*
        }
        mod threads {
            $( #[test] fn $name() { super::$name(dsh_core::Executor::Threads) } )*
        }
    };
}

pub fn add(rt: &Runtime, name: &str, kind: Kind, period: Duration, s: FnSchema) -> Context {
    rt.add(name, kind, period, Arc::new(s), Placement::default())
        .expect("add")
}

/// Runs a virtual-clock runtime for `secs` simulated seconds.
pub fn run_for(rt: &Runtime, secs: f64) {
    rt.run(Some(Duration::from_secs_f64(secs)), &mut || false)
        .expect("run");
}

/// A region that reads a numeric stimulus and compares it.
pub fn region(schema: &'static str, key: &'static str, pred: fn(f64) -> bool) -> Arc<dyn Region> {
    Arc::new(move |cx: &Context| {
        let v = cx
            .stimulus(schema, key)?
            .and_then(|(v, _)| v.as_f64())
            .unwrap_or(f64::NAN);
        Ok(pred(v))
    })
}

pub fn wake_opts(region: Option<Arc<dyn Region>>, default: bool) -> WakeOptions {
    WakeOptions {
        region,
        default: Some(default),
        ..Default::default()
    }
}

/// The state transitions of `schema` in the trace, as (from, to).
pub fn transitions(rt: &Runtime, schema: &str) -> Vec<(State, State)> {
    rt.trace_since(0)
        .into_iter()
        .filter_map(|e| match e.kind {
            EventKind::State {
                schema: s,
                from,
                to,
                ..
            } if &*s == schema => Some((from, to)),
            _ => None,
        })
        .collect()
}

pub fn arbitrations(rt: &Runtime) -> Vec<Arbitration> {
    rt.trace_since(0)
        .into_iter()
        .filter_map(|e| match e.kind {
            EventKind::Arbitration(a) => Some(*a),
            _ => None,
        })
        .collect()
}
