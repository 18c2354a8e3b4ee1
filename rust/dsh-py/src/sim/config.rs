//! Checked conversions of the simulator's Python arguments (models, sonar and odometry modes);
//! their errors are `InvalidArgumentError`s (`crate::errors`).

use std::f64::consts::FRAC_PI_2;

use dsh_sim::{OdometryConfig, OdometryErrorMode, RobotModel, SonarConfig, SonarMode, SonarTiming};
use pyo3::prelude::*;

pub fn value_err(what: &str, value: impl std::fmt::Display) -> PyErr {
    crate::errors::invalid(format!("invalid {what}: {value}"))
}

pub fn model_named(name: &str) -> PyResult<RobotModel> {
    RobotModel::by_name(name).ok_or_else(|| {
        value_err(
            "robot model",
            format!("{name:?} (choose p2dx, p3dx or p3at)"),
        )
    })
}

pub fn sonar_mode_of(
    mode: &str,
    cone_rays: usize,
    cone_fov: f64,
    specular_incidence: f64,
) -> PyResult<SonarMode> {
    match mode {
        "single" => Ok(SonarMode::Single),
        "cone" if (1..=1000).contains(&cone_rays) && cone_fov.is_finite() && cone_fov >= 0.0 => {
            Ok(SonarMode::Cone {
                rays: cone_rays,
                fov: cone_fov,
            })
        }
        "cone" => Err(value_err(
            "sonar cone (rays 1..1000, fov >= 0)",
            format!("{cone_rays} rays, {cone_fov} rad"),
        )),
        "specular"
            if specular_incidence.is_finite()
                && (0.0..=FRAC_PI_2).contains(&specular_incidence) =>
        {
            Ok(SonarMode::Specular {
                max_incidence: specular_incidence,
            })
        }
        "specular" => Err(value_err(
            "specular incidence (0..pi/2 rad)",
            specular_incidence,
        )),
        other => Err(value_err(
            "sonar mode (\"single\", \"cone\" or \"specular\")",
            format!("{other:?}"),
        )),
    }
}

pub fn sonar_config(mode: SonarMode, timing: &str, noise: f64) -> PyResult<SonarConfig> {
    let timing = match timing {
        "firmware" => SonarTiming::Firmware { cycle: 0.04 },
        "every_step" => SonarTiming::EveryStep,
        other => {
            return Err(value_err(
                "sonar timing (\"firmware\" or \"every_step\")",
                format!("{other:?}"),
            ));
        }
    };
    if !(noise.is_finite() && noise >= 0.0) {
        return Err(value_err("sonar noise", noise));
    }
    Ok(SonarConfig {
        mode,
        timing,
        noise,
    })
}

pub fn odometry_config(
    mode: &str,
    trans_error: f64,
    rot_error: f64,
    slip: f64,
) -> PyResult<OdometryConfig> {
    let mode = match mode {
        "none" => OdometryErrorMode::None,
        "random_init" => OdometryErrorMode::RandomInit,
        "each_update" => OdometryErrorMode::RandomEachUpdate,
        "fixed" => OdometryErrorMode::Fixed,
        other => {
            return Err(value_err(
                "odometry error mode (\"none\", \"random_init\", \"each_update\" or \"fixed\")",
                format!("{other:?}"),
            ));
        }
    };
    // Fixed factors are signed (a wheel smaller or larger); the others are magnitudes.
    let fixed = mode == OdometryErrorMode::Fixed;
    let ok = |v: f64| v.is_finite() && v < 1.0 && if fixed { v > -1.0 } else { v >= 0.0 };
    for (what, v) in [
        ("translational odometry error", trans_error),
        ("rotational odometry error", rot_error),
    ] {
        if !ok(v) {
            return Err(value_err(what, v));
        }
    }
    if !(slip.is_finite() && (0.0..=1.0).contains(&slip)) {
        return Err(value_err("odometry slip (0 to 1)", slip));
    }
    Ok(OdometryConfig {
        mode,
        trans_error,
        rot_error,
        slip,
    })
}
