//! The schema semantics of DESIGN section 3, under the virtual clock and both executors.

mod common;

use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use common::*;
use dsh_core::*;

/// A shared number the test changes and a perceptual schema publishes as stimulus `d`.
struct Dial(Arc<AtomicU64>);

impl Dial {
    fn new(v: f64) -> Dial {
        Dial(Arc::new(AtomicU64::new(v.to_bits())))
    }
    fn set(&self, v: f64) {
        self.0.store(v.to_bits(), Ordering::SeqCst);
    }
    fn sensor(&self) -> FnSchema {
        let d = self.0.clone();
        FnSchema::body(move |cx| {
            cx.publish(vec![(
                "d".into(),
                Value::Float(f64::from_bits(d.load(Ordering::SeqCst))),
            )]);
            Ok(())
        })
    }
}

/// gotopoint-like level: `sensor` feeds the regions of `near`, `mid` and `far`, `stop` is default.
fn three_level(rt: &Runtime, dial: &Dial, parent: FnSchema) {
    add(rt, "sensor", Kind::Perceptual, ms(100), dial.sensor());
    for name in ["stop", "follow", "advance"] {
        add(rt, name, Kind::Motor, ms(100), FnSchema::default());
    }
    add(rt, "parent", Kind::Motor, ms(100), parent);
}

/// A parent that wakes `sensor` and gives stop (the default), follow and advance regions
/// over its stimulus `d`.
fn parent_with(
    stop: fn(f64) -> bool,
    follow: fn(f64) -> bool,
    advance: fn(f64) -> bool,
) -> FnSchema {
    FnSchema::body(move |cx| {
        cx.wake("sensor", WakeOptions::default())?;
        cx.wake("stop", wake_opts(Some(region("sensor", "d", stop)), true))?;
        cx.wake(
            "follow",
            wake_opts(Some(region("sensor", "d", follow)), false),
        )?;
        cx.wake(
            "advance",
            wake_opts(Some(region("sensor", "d", advance)), false),
        )?;
        Ok(())
    })
}

/// Disjoint regions, as gotopoint's.
fn standard_parent() -> FnSchema {
    parent_with(|d| d < 0.2, |d| (0.2..1.0).contains(&d), |d| d >= 1.0)
}

/// follow's region covers stop's: they overlap below 0.2.
fn overlapping_parent() -> FnSchema {
    parent_with(|d| d < 0.2, |d| d < 1.0, |d| d >= 1.0)
}

fn situation_activates_one_child_per_level(ex: Executor) {
    let rt = virtual_rt(ex);
    let dial = Dial::new(5.0);
    three_level(&rt, &dial, standard_parent());
    rt.start("parent", vec![]).unwrap();
    run_for(&rt, 1.0);
    assert_eq!(rt.state("parent").unwrap(), State::Active);
    assert_eq!(rt.state("advance").unwrap(), State::Active);
    assert_eq!(rt.state("follow").unwrap(), State::Checking);
    assert_eq!(rt.state("stop").unwrap(), State::Checking);
    assert!(
        transitions(&rt, "stop")
            .iter()
            .all(|&(_, to)| to != State::Active),
        "no false absence on waking"
    );
    assert!(
        arbitrations(&rt).is_empty(),
        "a woken level waits for every region before deciding"
    );
    dial.set(0.5);
    run_for(&rt, 1.0);
    assert_eq!(rt.state("follow").unwrap(), State::Active);
    assert_eq!(rt.state("advance").unwrap(), State::Checking);
    dial.set(0.1);
    run_for(&rt, 1.0);
    assert_eq!(rt.state("stop").unwrap(), State::Active);
    let follow = transitions(&rt, "follow");
    assert!(
        follow.contains(&(State::Ready, State::Active))
            || follow.contains(&(State::Checking, State::Active))
    );
    // Siblings see each other's last region value, so a switch may show a transient overlap,
    // which the default rule resolves in favour of the schema already in control.
    for a in arbitrations(&rt) {
        assert_eq!(a.situation, Situation::Overlap);
        assert!(a.decision.is_some());
    }
}

/// gotopoint's regions as declarative areas of the stimulus space, evaluated with no callback.
fn area_parent() -> FnSchema {
    FnSchema::body(|cx| {
        let d = || Stimulus::new("sensor", "d");
        cx.wake("sensor", WakeOptions::default())?;
        let stop = Area::Below(d(), 0.2);
        cx.wake("stop", wake_opts(Some(Arc::new(stop)), true))?;
        let follow = Area::Between(d(), 0.2, 1.0);
        cx.wake("follow", wake_opts(Some(Arc::new(follow)), false))?;
        let advance = Area::Above(d(), 1.0);
        cx.wake("advance", wake_opts(Some(Arc::new(advance)), false))?;
        Ok(())
    })
}

fn declarative_areas_select_like_callables_and_are_traced_once(ex: Executor) {
    let rt = virtual_rt(ex);
    let dial = Dial::new(5.0);
    three_level(&rt, &dial, area_parent());
    rt.start("parent", vec![]).unwrap();
    for (d, winner) in [
        (5.0, "advance"),
        (0.5, "follow"),
        (0.1, "stop"),
        (2.0, "advance"),
    ] {
        dial.set(d);
        run_for(&rt, 1.0);
        for name in ["stop", "follow", "advance"] {
            let expected = if name == winner {
                State::Active
            } else {
                State::Checking
            };
            assert_eq!(rt.state(name).unwrap(), expected, "{name} at d = {d}");
        }
    }
    // Given again each parent iteration, the same area is one trace event, not one per wake.
    let regions: Vec<_> = rt
        .trace_since(0)
        .into_iter()
        .filter_map(|e| match e.kind {
            EventKind::Region { schema, region, .. } => Some((schema.to_string(), region)),
            _ => None,
        })
        .collect();
    assert_eq!(
        regions,
        [
            ("stop".to_string(), "sensor.d < 0.2".to_string()),
            ("follow".into(), "0.2 <= sensor.d < 1.0".into()),
            ("advance".into(), "sensor.d >= 1.0".into()),
        ]
    );
    let info = rt.hierarchy();
    let follow = info.iter().find(|i| &*i.name == "follow").unwrap();
    assert_eq!(follow.region.as_deref(), Some("0.2 <= sensor.d < 1.0"));
    let advance = info.iter().find(|i| &*i.name == "advance").unwrap();
    assert!(advance.wants && !follow.wants);
}

fn absence_gives_control_to_the_default_child(ex: Executor) {
    let rt = virtual_rt(ex);
    let dial = Dial::new(f64::NAN); // no region matches NaN
    three_level(&rt, &dial, standard_parent());
    rt.start("parent", vec![]).unwrap();
    run_for(&rt, 1.0);
    assert_eq!(rt.state("stop").unwrap(), State::Active);
    let arbs = arbitrations(&rt);
    assert!(!arbs.is_empty());
    let a = &arbs[0];
    assert_eq!(a.situation, Situation::Absence);
    assert_eq!(&*a.decider, "default");
    assert_eq!(a.decision.as_deref(), Some("stop"));
    assert!(a.regions.iter().all(|(_, v)| !v));
    assert!(
        a.stimuli
            .iter()
            .any(|(s, k, _)| &**s == "sensor" && k == "d")
    );
}

fn overlap_keeps_the_active_child_by_default(ex: Executor) {
    let rt = virtual_rt(ex);
    let dial = Dial::new(0.5);
    let parent = overlapping_parent();
    three_level(&rt, &dial, parent);
    rt.start("parent", vec![]).unwrap();
    run_for(&rt, 1.0);
    assert_eq!(rt.state("follow").unwrap(), State::Active);
    dial.set(0.1); // stop and follow both match: follow is ACTIVE and keeps control
    run_for(&rt, 1.0);
    assert_eq!(rt.state("follow").unwrap(), State::Active);
    assert_eq!(rt.state("stop").unwrap(), State::Ready);
    let a = arbitrations(&rt).pop().expect("an overlap arbitration");
    assert_eq!(a.situation, Situation::Overlap);
    assert_eq!(
        a.candidates
            .iter()
            .map(|c| c.to_string())
            .collect::<Vec<_>>(),
        ["stop", "follow"]
    );
    assert_eq!(a.decision.as_deref(), Some("follow"));
}

fn parent_arbitration_picks_the_winner_and_changes_children(ex: Executor) {
    let rt = virtual_rt(ex);
    let dial = Dial::new(0.1);
    let calls = Arc::new(AtomicUsize::new(0));
    let c2 = calls.clone();
    let parent = overlapping_parent().with_arb(move |cx, conflict| {
        c2.fetch_add(1, Ordering::SeqCst);
        assert_eq!(conflict.level, "parent");
        // Modulate a child from inside the arbitration, then pick the last candidate.
        cx.wake(
            "stop",
            WakeOptions {
                // No `default` given: the child stays the level's default.
                params: vec![("speed".into(), Value::Float(0.0))],
                ..Default::default()
            },
        )?;
        Ok(conflict
            .candidates
            .last()
            .map_or(Decision::NoWinner, |c| Decision::Winner(c.clone())))
    });
    three_level(&rt, &dial, parent);
    rt.start("parent", vec![]).unwrap();
    run_for(&rt, 1.0);
    assert!(calls.load(Ordering::SeqCst) > 0);
    assert_eq!(
        rt.state("follow").unwrap(),
        State::Active,
        "the parent chose the last candidate"
    );
    let a = arbitrations(&rt).pop().unwrap();
    assert_eq!(&*a.decider, "parent");
    let info = rt
        .hierarchy()
        .into_iter()
        .find(|i| &*i.name == "stop")
        .unwrap();
    assert!(info.default, "re-modulating did not unmark the default");
    assert_eq!(info.params.get("speed"), Some(&Value::Float(0.0)));
}

fn arbitration_can_choose_no_winner(ex: Executor) {
    let rt = virtual_rt(ex);
    let dial = Dial::new(0.1);
    let parent = standard_parent().with_arb(|_, _| Ok(Decision::NoWinner));
    three_level(&rt, &dial, parent);
    rt.start("parent", vec![]).unwrap();
    dial.set(f64::NAN);
    run_for(&rt, 1.0);
    for c in ["stop", "follow", "advance"] {
        assert_ne!(rt.state(c).unwrap(), State::Active, "{c}");
    }
}

fn escalation_reaches_the_grandparent_which_reconfigures(ex: Executor) {
    let rt = virtual_rt(ex);
    let dial = Dial::new(f64::NAN);
    let escalations = Arc::new(Mutex::new(Vec::<Conflict>::new()));
    let seen = escalations.clone();
    let parent = standard_parent().with_arb(|_, _| Ok(Decision::Escalate));
    three_level(&rt, &dial, parent);
    // The grandparent hands the level's default on absence, and asks the level to go slower.
    let grand = FnSchema::body(|cx| Ok(cx.wake("parent", WakeOptions::default())?)).with_arb(
        move |cx, c| {
            seen.lock().unwrap().push(c.clone());
            cx.set_period("parent", ms(200))?;
            Ok(Decision::Winner("advance".into()))
        },
    );
    add(&rt, "grand", Kind::Motor, ms(100), grand);
    rt.start("grand", vec![]).unwrap();
    run_for(&rt, 1.0);
    let seen = escalations.lock().unwrap();
    assert!(!seen.is_empty());
    assert_eq!(seen[0].escalated_from.as_deref(), Some("parent"));
    assert_eq!(seen[0].level, "parent");
    assert_eq!(rt.state("advance").unwrap(), State::Active);
    let a = arbitrations(&rt).pop().unwrap();
    assert_eq!(&*a.decider, "grand");
    assert_eq!(
        a.escalated_by
            .iter()
            .map(|n| n.to_string())
            .collect::<Vec<_>>(),
        ["parent"]
    );
    let parent_info = rt
        .hierarchy()
        .into_iter()
        .find(|i| &*i.name == "parent")
        .unwrap();
    assert_eq!(parent_info.period, ms(200));
}

fn only_active_schemas_run_their_body_and_leaving_active_releases_the_subtree(ex: Executor) {
    let rt = virtual_rt(ex);
    let dial = Dial::new(5.0);
    let advance_body = Arc::new(AtomicUsize::new(0));
    let follow_body = Arc::new(AtomicUsize::new(0));
    add(&rt, "sensor", Kind::Perceptual, ms(100), dial.sensor());
    add(&rt, "stop", Kind::Motor, ms(100), FnSchema::default());
    let fb = follow_body.clone();
    add(
        &rt,
        "follow",
        Kind::Motor,
        ms(100),
        FnSchema::body(move |_| {
            fb.fetch_add(1, Ordering::SeqCst);
            Ok(())
        }),
    );
    let ab = advance_body.clone();
    // advance wakes a child of its own: it must sleep when advance leaves ACTIVE.
    add(
        &rt,
        "advance",
        Kind::Motor,
        ms(100),
        FnSchema::body(move |cx| {
            ab.fetch_add(1, Ordering::SeqCst);
            Ok(cx.wake("wheel", WakeOptions::default())?)
        }),
    );
    add(&rt, "wheel", Kind::Motor, ms(100), FnSchema::default());
    add(&rt, "parent", Kind::Motor, ms(100), standard_parent());
    rt.start("parent", vec![]).unwrap();
    run_for(&rt, 1.0);
    assert!(advance_body.load(Ordering::SeqCst) >= 8);
    assert_eq!(
        follow_body.load(Ordering::SeqCst),
        0,
        "a CHECKING schema never runs its body"
    );
    assert_eq!(rt.state("wheel").unwrap(), State::Active);
    dial.set(0.5);
    run_for(&rt, 1.0);
    assert_eq!(rt.state("advance").unwrap(), State::Checking);
    assert_eq!(
        rt.state("wheel").unwrap(),
        State::Slept,
        "leaving ACTIVE released the subtree"
    );
    assert!(follow_body.load(Ordering::SeqCst) >= 8);
    // Releasing the root puts the whole hierarchy back in the pool.
    rt.release("parent").unwrap();
    run_for(&rt, 0.5);
    for s in ["parent", "sensor", "stop", "follow", "advance", "wheel"] {
        assert_eq!(rt.state(s).unwrap(), State::Slept, "{s}");
    }
}

fn perceptual_schemas_are_reference_counted_and_stimuli_age(ex: Executor) {
    let rt = virtual_rt(ex);
    let dial = Dial::new(1.0);
    add(&rt, "sensor", Kind::Perceptual, ms(100), dial.sensor());
    let keep_a = Arc::new(AtomicBool::new(true));
    let keep_b = Arc::new(AtomicBool::new(true));
    for (name, keep) in [("a", keep_a.clone()), ("b", keep_b.clone())] {
        add(
            &rt,
            name,
            Kind::Motor,
            ms(100),
            FnSchema::body(move |cx| {
                if keep.load(Ordering::SeqCst) {
                    Ok(cx.wake("sensor", WakeOptions::default())?)
                } else if cx.state_of("sensor")? != State::Slept {
                    cx.release("sensor").or(Ok(()))
                } else {
                    Ok(())
                }
            }),
        );
    }
    rt.start("a", vec![]).unwrap();
    rt.start("b", vec![]).unwrap();
    run_for(&rt, 1.0);
    let info = rt
        .hierarchy()
        .into_iter()
        .find(|i| &*i.name == "sensor")
        .unwrap();
    assert_eq!(info.holders, [Arc::from("a"), Arc::from("b")]);
    keep_a.store(false, Ordering::SeqCst);
    run_for(&rt, 0.5);
    assert_eq!(
        rt.state("sensor").unwrap(),
        State::Active,
        "b still holds it"
    );
    keep_b.store(false, Ordering::SeqCst);
    run_for(&rt, 0.5);
    assert_eq!(rt.state("sensor").unwrap(), State::Slept);
    let (_, produced) = rt
        .context("sensor")
        .unwrap()
        .stimulus("sensor", "d")
        .unwrap()
        .unwrap();
    run_for(&rt, 1.0);
    let (value, still) = rt
        .context("sensor")
        .unwrap()
        .stimulus("sensor", "d")
        .unwrap()
        .unwrap();
    assert_eq!(
        value,
        Value::Float(1.0),
        "a SLEPT schema's stimuli still exist"
    );
    assert_eq!(produced, still, "but they are outdated");
    assert!(rt.now().since(still).as_secs_f64() >= 1.0);
}

fn period_is_a_modulation_parameter_of_a_running_child(ex: Executor) {
    let rt = virtual_rt(ex);
    let count = Arc::new(AtomicUsize::new(0));
    let c = count.clone();
    add(
        &rt,
        "child",
        Kind::Perceptual,
        ms(100),
        FnSchema::body(move |_| {
            c.fetch_add(1, Ordering::SeqCst);
            Ok(())
        }),
    );
    let fast = Arc::new(AtomicBool::new(false));
    let f = fast.clone();
    add(
        &rt,
        "parent",
        Kind::Motor,
        ms(100),
        FnSchema::body(move |cx| {
            let period = if f.load(Ordering::SeqCst) {
                ms(10)
            } else {
                ms(100)
            };
            Ok(cx.wake(
                "child",
                WakeOptions {
                    period: Some(period),
                    ..Default::default()
                },
            )?)
        }),
    );
    rt.start("parent", vec![]).unwrap();
    run_for(&rt, 1.0);
    let slow = count.swap(0, Ordering::SeqCst);
    assert!((9..=11).contains(&slow), "{slow}");
    fast.store(true, Ordering::SeqCst);
    run_for(&rt, 1.0);
    let quick = count.load(Ordering::SeqCst);
    assert!((90..=101).contains(&quick), "{quick}");
    assert!(rt.trace_since(0).iter().any(|e| matches!(&e.kind, EventKind::Period { schema, period, .. } if &**schema == "child" && *period == ms(10))));
}

fn a_failing_callback_takes_its_schema_out_of_control_and_is_reported(ex: Executor) {
    let rt = virtual_rt(ex);
    let dial = Dial::new(5.0);
    add(&rt, "sensor", Kind::Perceptual, ms(100), dial.sensor());
    add(&rt, "stop", Kind::Motor, ms(100), FnSchema::default());
    add(&rt, "follow", Kind::Motor, ms(100), FnSchema::default());
    let n = Arc::new(AtomicUsize::new(0));
    let n2 = n.clone();
    add(
        &rt,
        "advance",
        Kind::Motor,
        ms(100),
        FnSchema::body(move |_| {
            if n2.fetch_add(1, Ordering::SeqCst) == 3 {
                return Err(CallbackError {
                    message: "ValueError: boom".into(),
                    traceback: "line 1".into(),
                });
            }
            Ok(())
        }),
    );
    add(&rt, "parent", Kind::Motor, ms(100), standard_parent());
    rt.start("parent", vec![]).unwrap();
    run_for(&rt, 2.0);
    assert_eq!(
        n.load(Ordering::SeqCst),
        4,
        "a faulted schema does not run again"
    );
    assert_eq!(
        rt.state("stop").unwrap(),
        State::Active,
        "absence: the default child took control"
    );
    assert_eq!(
        rt.state("parent").unwrap(),
        State::Active,
        "the runtime kept going"
    );
    let errors = rt.take_errors();
    assert_eq!(errors.len(), 1);
    assert_eq!(errors[0].schema, "advance");
    assert_eq!(errors[0].callback, "iteration");
    assert_eq!(errors[0].error.traceback, "line 1");
    assert!(rt.trace_since(0).iter().any(|e| e.type_name() == "error"));
}

fn a_motor_schema_belongs_to_one_level_at_a_time(ex: Executor) {
    let rt = virtual_rt(ex);
    add(&rt, "child", Kind::Motor, ms(100), FnSchema::default());
    let second_error = Arc::new(Mutex::new(None));
    let e2 = second_error.clone();
    add(
        &rt,
        "p1",
        Kind::Motor,
        ms(100),
        FnSchema::body(|cx| Ok(cx.wake("child", WakeOptions::default())?)),
    );
    add(
        &rt,
        "p2",
        Kind::Motor,
        ms(100),
        FnSchema::body(move |cx| {
            *e2.lock().unwrap() = cx.wake("child", WakeOptions::default()).err();
            Ok(())
        }),
    );
    rt.start("p1", vec![]).unwrap();
    run_for(&rt, 0.25);
    rt.start("p2", vec![]).unwrap();
    run_for(&rt, 0.25);
    assert!(
        matches!(&*second_error.lock().unwrap(), Some(Error::Busy { parent, .. }) if parent == "p1")
    );
    assert!(matches!(
        rt.start("nope", vec![]),
        Err(Error::UnknownSchema(_))
    ));
}

fn checking_schemas_cannot_wake_others(ex: Executor) {
    let rt = virtual_rt(ex);
    add(&rt, "x", Kind::Motor, ms(100), FnSchema::default());
    let seen = Arc::new(Mutex::new(None));
    let s2 = seen.clone();
    let pre = FnSchema::default().with_pre(move |cx| {
        *s2.lock().unwrap() = cx.wake("x", WakeOptions::default()).err();
        Ok(false)
    });
    add(&rt, "root", Kind::Motor, ms(100), pre);
    rt.start("root", vec![]).unwrap();
    run_for(&rt, 0.3);
    assert_eq!(rt.state("root").unwrap(), State::Checking);
    assert!(matches!(&*seen.lock().unwrap(), Some(Error::NotAllowed(_))));
    assert_eq!(rt.state("x").unwrap(), State::Slept);
}

/// The deterministic part of the trace of one run of a small hierarchy with a changing world.
fn scripted_run(seed: u64, ex: Executor) -> Vec<String> {
    let rt = Runtime::with_executor(ClockKind::Virtual, ex, seed, Arc::new(NoHost));
    let dial = Dial::new(5.0);
    let d = dial.0.clone();
    let mut x = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    add(
        &rt,
        "world",
        Kind::Perceptual,
        ms(30),
        FnSchema::body(move |_| Ok(())),
    );
    three_level(&rt, &dial, standard_parent());
    rt.start("parent", vec![]).unwrap();
    for _ in 0..40 {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        d.store(
            (((x >> 33) % 300) as f64 / 100.0).to_bits(),
            Ordering::SeqCst,
        );
        run_for(&rt, 0.37);
    }
    rt.trace_since(0)
        .into_iter()
        .map(|mut e| {
            e.wall = None;
            e.to_json()
        })
        .collect()
}

fn same_program_and_seed_give_the_identical_trace(ex: Executor) {
    let a = scripted_run(7, ex);
    let b = scripted_run(7, ex);
    assert!(a.len() > 100);
    assert_eq!(a, b);
    assert_ne!(
        a,
        scripted_run(8, ex),
        "the scripted world depends on the seed"
    );
}

fn trace_is_written_as_json_lines(ex: Executor) {
    let rt = virtual_rt(ex);
    let dial = Dial::new(0.5);
    three_level(&rt, &dial, standard_parent());
    let dir = std::env::temp_dir().join(format!("dsh-trace-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("trace.jsonl");
    rt.start("parent", vec![]).unwrap();
    run_for(&rt, 0.5);
    rt.trace_to(&path).unwrap();
    run_for(&rt, 0.5);
    rt.flush_trace().unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), rt.trace_since(0).len());
    assert!(
        lines
            .iter()
            .all(|l| l.starts_with("{\"seq\":") && l.ends_with('}'))
    );
    assert!(
        lines
            .iter()
            .any(|l| l.contains("\"type\":\"iteration\"") && l.contains("\"wall\":"))
    );
    std::fs::remove_dir_all(&dir).ok();
}

fn a_panicking_schema_is_taken_out_of_control_and_the_clock_goes_on(ex: Executor) {
    let rt = virtual_rt(ex);
    let n = Arc::new(AtomicUsize::new(0));
    let n2 = n.clone();
    add(
        &rt,
        "bad",
        Kind::Perceptual,
        ms(100),
        FnSchema::body(|_| panic!("bug in a schema")),
    );
    add(
        &rt,
        "good",
        Kind::Perceptual,
        ms(100),
        FnSchema::body(move |_| {
            n2.fetch_add(1, Ordering::SeqCst);
            Ok(())
        }),
    );
    rt.start("bad", vec![]).unwrap();
    rt.start("good", vec![]).unwrap();
    run_for(&rt, 1.0);
    assert_eq!(
        n.load(Ordering::SeqCst),
        10,
        "the virtual clock kept granting turns"
    );
    let errors = rt.take_errors();
    assert_eq!(errors.len(), 1);
    assert!(errors[0].error.message.contains("bug in a schema"));
}

#[test]
fn both_executors_give_the_identical_trace() {
    let lanes = scripted_run(7, Executor::Lanes);
    assert!(lanes.len() > 100);
    assert_eq!(lanes, scripted_run(7, Executor::Threads));
}

under_both_executors!(
    declarative_areas_select_like_callables_and_are_traced_once,
    situation_activates_one_child_per_level,
    absence_gives_control_to_the_default_child,
    overlap_keeps_the_active_child_by_default,
    parent_arbitration_picks_the_winner_and_changes_children,
    arbitration_can_choose_no_winner,
    escalation_reaches_the_grandparent_which_reconfigures,
    only_active_schemas_run_their_body_and_leaving_active_releases_the_subtree,
    perceptual_schemas_are_reference_counted_and_stimuli_age,
    period_is_a_modulation_parameter_of_a_running_child,
    a_failing_callback_takes_its_schema_out_of_control_and_is_reported,
    a_motor_schema_belongs_to_one_level_at_a_time,
    checking_schemas_cannot_wake_others,
    same_program_and_seed_give_the_identical_trace,
    trace_is_written_as_json_lines,
    a_panicking_schema_is_taken_out_of_control_and_the_clock_goes_on
);
