//! `seampilot fit-caustic FILE.csv`: the ISO 11146 caustic fit of the focus
//! calibration ([`crate::backend::focus::caustic`]) on a caustic measured
//! elsewhere — a CSV with a `z_mm` column and either `d_um` or `dx_um` and
//! `dy_um` (then each axis is fitted too: astigmatism). `#` lines are
//! comments; `,`, `;` or tabs separate the fields. The beam is taken to meet
//! the planes square (no oblique stretch), the diameters as D4σ.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{Context, bail};
use clap::Args;
use nalgebra::Vector3;
use serde_json::json;

use crate::backend::devices::BeamMeasurement;
use crate::backend::focus::caustic::{
    BeamNoise, CausticAxes, CausticFit, CausticPlane, ScanGeometry, fit_caustic, fit_caustic_axes,
};
use crate::geometry::Location;

/// Arguments of `seampilot fit-caustic`.
#[derive(Debug, Args)]
pub struct FitCausticArgs {
    /// The caustic: columns `z_mm` and `d_um`, or `z_mm`, `dx_um` and `dy_um`.
    pub file: PathBuf,
    /// The laser's wavelength (nm), for M².
    #[arg(long, default_value_t = 1064.0)]
    pub wavelength_nm: f64,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// The diameters' relative noise the fit weights with (1 %, a beam
/// analyzer's usual repeatability); it sets the weights, not the result of an
/// exact hyperbola.
const DIAMETER_NOISE_PCT: f64 = 1.0;

/// Below this M² a fit is refused: a measurement of a near-perfect beam
/// scatters around 1 by a few per cent, never by half.
const MIN_M2: f64 = 0.5;

/// The largest caustic file read (bytes): 1 MiB, some 60,000 lines.
const MAX_CAUSTIC_BYTES: u64 = 1 << 20;

/// The most planes a fit takes. ISO 11146 asks for at least 10; a beam
/// analyzer's scan has tens. The fit's memory grows with the square of the
/// count (5,000 planes took 398 MB, 20,000 aborted after 3.2 GB: issue 26).
pub const MAX_CAUSTIC_PLANES: usize = 1000;

/// ISO 11146: at least 10 planes, at least 5 of them within one Rayleigh length.
fn iso_notes(f: &CausticFit, zs_mm: &[f64]) -> Vec<String> {
    let mut notes = Vec::new();
    // ISO 11146: the planes lie on both sides of the waist, half of them
    // within one Rayleigh length and half beyond two.
    let (lo, hi) = zs_mm
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), z| {
            (a.min(*z), b.max(*z))
        });
    if f.z0_mm < lo || f.z0_mm > hi {
        notes.push(format!(
            "the waist z0 = {:.3} mm lies outside the scanned range {lo:.3} … {hi:.3} mm: the fit extrapolates; scan across the waist (ISO 11146: planes on both sides)",
            f.z0_mm
        ));
    }
    let beyond = zs_mm
        .iter()
        .filter(|z| (**z - f.z0_mm).abs() > 2.0 * f.rayleigh_mm)
        .count();
    if beyond < 5 {
        notes.push(format!(
            "ISO 11146 asks for at least 5 planes beyond two Rayleigh lengths of the waist; {beyond} are"
        ));
    }
    if f.m2 < 1.0 {
        notes.push(format!(
            "M² = {:.3} is below 1, which no beam has: within the fit's noise only if it is close to 1",
            f.m2
        ));
    }
    if f.planes < 10 {
        notes.push(format!(
            "ISO 11146 asks for at least 10 planes; this caustic has {}",
            f.planes
        ));
    }
    if f.within_rayleigh < 5 {
        notes.push(format!(
            "ISO 11146 asks for at least 5 planes within one Rayleigh length of the waist; {} are",
            f.within_rayleigh
        ));
    }
    notes
}

/// Read the caustic's planes, and whether it has per-axis diameters.
fn read_planes(text: &str, shown: &str) -> anyhow::Result<(Vec<CausticPlane>, bool)> {
    let mut rows = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let Some((_, header)) = rows.next() else {
        bail!("no header line (z_mm and d_um, or z_mm, dx_um and dy_um): {shown}");
    };
    let sep = if header.contains('\t') {
        '\t'
    } else if header.contains(';') {
        ';'
    } else {
        ','
    };
    let names: Vec<String> = header
        .split(sep)
        .map(|n| n.trim().trim_matches('"').to_ascii_lowercase())
        .collect();
    let col = |n: &str| names.iter().position(|c| c == n);
    let Some(z) = col("z_mm") else {
        bail!("no `z_mm` column (found: {}): {shown}", names.join(", "));
    };
    let (d, dx, dy) = (col("d_um"), col("dx_um"), col("dy_um"));
    let per_axis = dx.is_some() && dy.is_some();
    if d.is_some() && (dx.is_some() || dy.is_some()) {
        bail!(
            "both a `d_um` column and `dx_um`/`dy_um`: give the mean diameter or the two axes, not both: {shown}"
        );
    }
    if !per_axis && (dx.is_some() || dy.is_some()) {
        bail!("`dx_um` needs `dy_um` beside it, and `dy_um` needs `dx_um`: {shown}");
    }
    if d.is_none() && !per_axis {
        bail!(
            "no diameters: a `d_um` column, or `dx_um` and `dy_um` (found: {}): {shown}",
            names.join(", ")
        );
    }
    let mut planes = Vec::new();
    for (i, row) in rows {
        let line = i + 1;
        let fields: Vec<&str> = row.split(sep).collect();
        let get = |c: usize, name: &str| -> anyhow::Result<f64> {
            // Quoted as the header may be (`"12.5"`).
            let t = fields
                .get(c)
                .map_or("", |f| f.trim().trim_matches('"').trim());
            match t.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => bail!("line {line}: {name}: `{t}` is not a finite number: {shown}"),
            }
        };
        let z_mm = get(z, "z_mm")?;
        let (dx_um, dy_um) = match (dx, dy) {
            (Some(x), Some(y)) if per_axis => (get(x, "dx_um")?, get(y, "dy_um")?),
            _ => {
                let v = get(d.unwrap_or(0), "d_um")?;
                (v, v)
            }
        };
        if !(dx_um > 0.0 && dy_um > 0.0) {
            bail!("line {line}: a diameter must be positive ({dx_um}, {dy_um} µm): {shown}");
        }
        let m = BeamMeasurement {
            t_s: 0.0,
            d4s_x_um: dx_um,
            d4s_y_um: dy_um,
            centroid_x_mm: 0.0,
            centroid_y_mm: 0.0,
            power_w: 0.0,
        };
        if planes.len() == MAX_CAUSTIC_PLANES {
            bail!(
                "line {line}: more than {MAX_CAUSTIC_PLANES} planes; a caustic needs 10 to a few hundred (ISO 11146): thin the scan: {shown}"
            );
        }
        planes.push(CausticPlane::new(z_mm, z_mm, &m, [1.0, 1.0]));
    }
    Ok((planes, per_axis))
}

/// The fit of a caustic file: the mean diameter, and each axis when given.
///
/// # Errors
/// An unreadable file, missing columns, a bad number (with its line), a
/// caustic without a waist.
pub fn fit_file(
    args: &FitCausticArgs,
) -> anyhow::Result<(CausticFit, Option<CausticAxes>, Vec<f64>)> {
    let shown = args.file.display().to_string();
    if !(args.wavelength_nm.is_finite() && args.wavelength_nm > 0.0) {
        bail!(
            "--wavelength-nm must be positive, not {}",
            args.wavelength_nm
        );
    }
    let text = crate::files::input::read_text_limited(&args.file, MAX_CAUSTIC_BYTES)
        .with_context(|| format!("reading failed: {shown}"))?;
    let (planes, per_axis) = read_planes(&text, &shown)?;
    let geo = ScanGeometry {
        plane: Location::identity(),
        beam: -Vector3::z(),
        scan: Vector3::z(),
    };
    let noise = BeamNoise {
        robot_um: 0.0,
        diameter_pct: DIAMETER_NOISE_PCT,
        centroid_um: 0.0,
    };
    let fit = fit_caustic(&planes, &geo, &noise, args.wavelength_nm, |s| s)
        .map_err(|e| anyhow::anyhow!("{e}: {shown}"))?;
    // An M² far below 1 is no measurement (diameters in mm, not µm, give
    // 0.000; a wrong wavelength 0.003): refused, not reported.
    if fit.m2 < MIN_M2 {
        bail!(
            "M² = {:.3} from this caustic, and no beam has M² below 1: are the diameters in µm (D4σ), and is --wavelength-nm {} right? {shown}",
            fit.m2,
            args.wavelength_nm
        );
    }
    let axes = if per_axis {
        Some(
            fit_caustic_axes(&planes, &geo, &noise, args.wavelength_nm, |s| s)
                .map_err(|e| anyhow::anyhow!("per axis: {e}: {shown}"))?,
        )
    } else {
        None
    };
    if let Some(a) = &axes
        && let Some((name, f)) = [("x", &a.x), ("y", &a.y)]
            .into_iter()
            .find(|(_, f)| f.m2 < MIN_M2)
    {
        bail!(
            "M² = {:.3} along {name}, and no beam has M² below 1: are the diameters in µm (D4σ)? {shown}",
            f.m2
        );
    }
    Ok((fit, axes, planes.iter().map(|p| p.z_mm).collect()))
}

fn line(name: &str, f: &CausticFit) -> String {
    format!(
        "  {name:<5} d0 = {:.1} µm at z0 = {:.4} mm (1σ {:.1} µm), zR = {:.3} mm, Θ = {:.2} mrad, M² = {:.3}, {} of {} planes within zR\n",
        f.d0_um,
        f.z0_mm,
        f.s0_sigma_um,
        f.rayleigh_mm,
        f.theta_mrad,
        f.m2,
        f.within_rayleigh,
        f.planes
    )
}

/// Run `seampilot fit-caustic`.
///
/// # Errors
/// As [`fit_file`].
pub fn run(args: &FitCausticArgs) -> anyhow::Result<()> {
    let (fit, axes, zs_mm) = fit_file(args)?;
    let n = zs_mm.len();
    let notes = iso_notes(&fit, &zs_mm);
    if args.json {
        let v = json!({
            "file": args.file,
            "wavelength_nm": args.wavelength_nm,
            "planes": n,
            "fit": fit,
            "x": axes.map(|a| a.x),
            "y": axes.map(|a| a.y),
            "astigmatism_mm": axes.map(|a| a.astigmatism_mm()),
            "iso11146_notes": notes,
        });
        outln!("{v}")?;
        return Ok(());
    }
    let mut out = format!(
        "caustic fit (ISO 11146, d² = d0² + Θ²·(z − z0)², D4σ), {n} planes, λ = {} nm: {}\n",
        args.wavelength_nm,
        args.file.display()
    );
    out.push_str(&line("mean", &fit));
    if let Some(a) = axes {
        out.push_str(&line("x", &a.x));
        out.push_str(&line("y", &a.y));
        let _ = writeln!(
            out,
            "  astigmatism z0x − z0y = {:+.4} mm",
            a.astigmatism_mm()
        );
    }
    for n in notes {
        let _ = writeln!(out, "  note: {n}");
    }
    out!("{out}")?;
    Ok(())
}
