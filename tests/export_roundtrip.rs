//! Export → import round trips, imports of tool lines written by hand the way
//! each controller's manual shows them, and the golden files.
//!
//! # Golden files (`tests/golden/`)
//! `input.tool.json` and `input.path.json` exported to every format give
//! `tool.<ext>` and `path.<ext>`; the test compares byte for byte. After an
//! intended change, regenerate with `SEAMPILOT_UPDATE_GOLDEN=1 cargo test
//! --test export_roundtrip` and read the diff.
//!
//! They were checked by eye once, against the documentation and public files
//! at hand when they were made; no controller was available. Per format, what
//! was checked and against what:
//! - V+ (the V+ Language Reference as remembered, confirmed by a public
//!   G-code-to-V+ converter that writes `.V2` files with `.PROGRAM name()`,
//!   `SET p = TRANS(..)`, `MOVES p`, `SPEED n MMPS ALWAYS`, `.END`): `;`
//!   comments, `TOOL` taking a transformation, location arrays `seam[i]`,
//!   `MOVE` / `MOVES`, `BREAK`, `FOR i = a TO b` … `END`, `AUTO`.
//! - VAL3 (the `.dtx` layout Stäubli Robotics Suite writes, as the public
//!   `RoboDK` Stäubli post-processors reproduce it): `<Database xmlns=".../VAL3/Data/2">`,
//!   `<Datas>`, `<Data name access xsi:type="array" type size>`, `<Value key x
//!   y z rx ry rz fatherId="flange[0]">` for a tool, `shoulder` / `elbow` /
//!   `wrist` and `fatherId="world[0]"` for a `pointRx`; names of at most 15
//!   characters.
//! - RAPID (the RAPID reference manual: its `orient` page re-read — q1 is the
//!   scalar part, its 30°-about-y example is `[0.965926,0,0.258819,0]`; the
//!   rest as remembered): `tooldata` `[robhold,[[x,y,z],[q1..q4]],[mass,[cog],
//!   [aom],ix,iy,iz]]` with tool0's load `[0.001,[0,0,0.001],..]`, `robtarget`
//!   with `9E+09` for unused external axes, `speeddata`
//!   `[v_tcp,v_ori,v_leax,v_reax]`, `ConfJ\Off` / `ConfL\Off`,
//!   `MoveL ..\WObj:=wobj0`.
//! - KRL (the KSS 8 manuals as remembered; the one format not re-read against
//!   a source here): `&ACCESS` / `&REL`, `DEF name( )` … `END`, `;` comments,
//!   `TOOL_DATA[n]={X ..,Y ..,Z ..,A ..,B ..,C ..}` as in `$config.dat`,
//!   `BAS(#INITMOV,0)`, `$VEL.CP` in m/s, `PTP` / `LIN` with a frame aggregate.
//! - FANUC (a public project's notes of what ROBOGUIDE loaded and exported back
//!   byte for byte): `/PROG`, `/ATTR` with tab-aligned keys, `/MN` lines
//!   `   1:  ... ;` with motion letters right after the colon, remarks `!text`
//!   of at most 32 characters, `PR[n]=P[m]` then `UTOOL[t]=PR[n]` (a TP
//!   program cannot write a frame from constants), the Cartesian `/POS` block
//!   (`UF : 0, UT : 1,\t\tCONFIG : 'N U T, 0, 0, 0',`, `X =   600.000  mm,`
//!   nine wide, three decimals, `.500` without its zero), CRLF line ends.
//! - `URScript` (the manual's signatures as remembered, and UR's description of
//!   the pose's rotation vector, axis times angle in radians): `def name():` …
//!   `end`, `#` comments, `set_tcp(p[x,y,z,rx,ry,rz])` in metres,
//!   `movej(pose, a, v)` (rad/s², rad/s), `movel(pose, a, v)` (m/s², m/s).
//!
//! The numbers in them are the conventions' (checked against hand-written
//! formulas in `export_rotations.rs`). One by hand: the path's first point,
//! `trans(600,-20,-480, 90,150,0)`, is KRL `A -90, B 30, C 180`, because
//! Ry(150) = Ry(180)·Ry(−30), Rz(90)·Ry(180) = Rz(−90)·Rx(180) (both are
//! [[0,−1,0],[−1,0,0],[0,0,−1]]) and Rx(180)·Ry(−30) = Ry(30)·Rx(180), so
//! Rz(90)·Ry(150) = Rz(−90)·Ry(30)·Rx(180); FANUC prints it `W 180, P 30,
//! R -90`, and VAL3 `rx -150, ry 0, rz 90`: Rx(−150)·Rz(90) and
//! Rz(90)·Ry(150) both map x to (0, −0.866, −0.5) and z to (0, 0.5, −0.866).

use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use seampilot::files::export::{Format, export_path, export_tool};
use seampilot::files::import::{ImportError, import_tool, import_tool_select, import_tools};
use seampilot::files::path::PathFile;
use seampilot::files::tool::ToolFile;
use seampilot::geometry::Location;

fn golden_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden")
}

/// What each format promises after rounding: position (mm) and matrix entries.
fn bound(format: Format) -> (f64, f64) {
    let euler = |half_deg: f64| 3.0 * half_deg.to_radians();
    match format {
        Format::Vplus | Format::Val3 | Format::Krl => (0.0005, euler(0.5e-4)),
        Format::Fanuc => (0.0005, euler(0.5e-3)),
        Format::Rapid => (0.0005, 8.0 * 0.5e-6),
        Format::Urscript => (0.0005, 3f64.sqrt() * 0.5e-6),
        Format::Json | Format::Csv => (1e-12, 1e-12),
    }
}

fn close(a: &Location, b: &Location, (mm, rot): (f64, f64)) -> Option<String> {
    let dp = (a.position() - b.position()).amax();
    let dr = (a.rotation() - b.rotation()).amax();
    (dp > mm * 1.01 + 1e-9 || dr > rot * 1.01 + 1e-12)
        .then(|| format!("{dp:e} mm (allowed {mm:e}), {dr:e} in the matrix (allowed {rot:e})"))
}

fn random_rotation(rng: &mut ChaCha8Rng) -> Matrix3<f64> {
    // A uniformly random unit quaternion → matrix (Shoemake).
    let (u1, u2, u3): (f64, f64, f64) = (rng.random(), rng.random(), rng.random());
    let tau = std::f64::consts::TAU;
    let (w, x, y, z) = (
        (1.0 - u1).sqrt() * (tau * u2).sin(),
        (1.0 - u1).sqrt() * (tau * u2).cos(),
        u1.sqrt() * (tau * u3).sin(),
        u1.sqrt() * (tau * u3).cos(),
    );
    Matrix3::new(
        1.0 - 2.0 * (y * y + z * z),
        2.0 * (x * y - w * z),
        2.0 * (x * z + w * y),
        2.0 * (x * y + w * z),
        1.0 - 2.0 * (x * x + z * z),
        2.0 * (y * z - w * x),
        2.0 * (x * z - w * y),
        2.0 * (y * z + w * x),
        1.0 - 2.0 * (x * x + y * y),
    )
}

/// Random tools, then tools at every convention's singularity.
fn tools() -> Vec<ToolFile> {
    let mut rng = ChaCha8Rng::seed_from_u64(33);
    let mut out = Vec::new();
    for i in 0..400 {
        let r = random_rotation(&mut rng);
        let p = Vector3::new(
            rng.random_range(-300.0..300.0),
            rng.random_range(-300.0..300.0),
            rng.random_range(0.0..500.0),
        );
        out.push(ToolFile::new(
            &format!("random {i}"),
            None,
            &Location::from_parts(p, r),
        ));
    }
    let singular = [
        "trans(0,0,250, 30,0,40)",    // Z-Y-Z pitch 0
        "trans(5,-5,250, 30,180,40)", // Z-Y-Z pitch 180
        "trans(1,2,3, 0,90,0)",       // Ry(90): X-Y-Z ry = 90, Z-Y-X B = 90
        "trans(1,2,3, 17,-90,-40)",   // ry / B = −90 with twists
        "trans(1,2,3, 0,180,0)",      // a half turn about y: w = 0
        "trans(1,2,3, 90,180,-90)",   // a half turn about x
        "trans(0,0,0, 0,0,180)",      // a half turn about z
        "trans(0,0,0, 0,0,0)",        // identity
    ];
    for (i, s) in singular.iter().enumerate() {
        let v: Vec<f64> = s
            .trim_start_matches("trans(")
            .trim_end_matches(')')
            .split(',')
            .map(|x| x.trim().parse().expect("number"))
            .collect();
        let a: [f64; 6] = v.try_into().expect("six");
        out.push(ToolFile::new(
            &format!("singular {i}"),
            None,
            &Location::from_array(a),
        ));
    }
    // rx(±90) compositions: the X-Y-Z and Z-Y-X singularities reached differently.
    out.push(ToolFile::new(
        "ry(90) then rz",
        None,
        &(Location::ry(90.0) * Location::rz(33.0) * Location::translation(1.0, 0.0, 200.0)),
    ));
    out.push(ToolFile::new(
        "rx then ry(-90)",
        None,
        &(Location::rx(-21.0) * Location::ry(-90.0)),
    ));
    out
}

#[test]
fn tools_survive_export_then_import_in_every_importable_format() {
    for &format in Format::all().iter().filter(|f| f.imports_tools()) {
        for tool in tools() {
            let text = export_tool(&tool, format).expect("exports");
            let back = import_tool(&text, format, &tool.name)
                .unwrap_or_else(|e| panic!("{format} {}: {e}\n{text}", tool.name));
            assert_eq!(back.name, tool.name);
            if let Some(why) = close(&back.location(), &tool.location(), bound(format)) {
                panic!("{format} {}: {why}\n{text}", tool.name);
            }
        }
    }
}

#[test]
fn json_round_trip_is_exact_and_keeps_the_calibration() {
    let tool = ToolFile::load(&golden_dir().join("input.tool.json")).expect("loads");
    let text = export_tool(&tool, Format::Json).expect("exports");
    let back = import_tool(&text, Format::Json, &tool.name).expect("imports");
    assert_eq!(back, tool);
}

#[test]
fn a_path_program_gives_back_the_tool_it_was_taught_with() {
    let path = PathFile::load(&golden_dir().join("input.path.json")).expect("loads");
    let tool = Location::from_array(path.tool.trans);
    for &format in Format::all()
        .iter()
        .filter(|f| f.imports_tools() && **f != Format::Json)
    {
        let text = export_path(&path, format).expect("exports");
        let back =
            import_tool(&text, format, "from path").unwrap_or_else(|e| panic!("{format}: {e}"));
        if let Some(why) = close(&back.location(), &tool, bound(format)) {
            panic!("{format}: {why}");
        }
    }
}

fn assert_trans(t: &ToolFile, expect: [f64; 6], what: &str) {
    let want = Location::from_array(expect);
    if let Some(why) = close(&t.location(), &want, (1e-9, 1e-9)) {
        panic!("{what}: {why}: got {}", t.location());
    }
}

#[test]
fn tool_lines_as_the_manuals_write_them() {
    // V+: a named transformation, omitted arguments zero.
    let t = import_tool("SET tool.sensor = TRANS(12.5,,250)\n", Format::Vplus, "v").expect("V+");
    assert_trans(&t, [12.5, 0.0, 250.0, 0.0, 0.0, 0.0], "V+");

    // KRL: Rz(90)·Rx(180) = [[0,1,0],[1,0,0],[0,0,−1]] = Rz(−90)·Ry(180) in Z-Y-Z.
    let t = import_tool(
        "TOOL_DATA[4]={X 10.5,Y -2.0,Z 150.0,A 90.0,B 0.0,C 180.0}",
        Format::Krl,
        "k",
    )
    .expect("KRL");
    assert_trans(&t, [10.5, -2.0, 150.0, -90.0, 180.0, 0.0], "KRL");

    // RAPID: the reference manual's gripper, [0.924,0,0.383,0] ≈ 45° about y
    // (cos 22.5° = 0.92388, sin 22.5° = 0.38268: normalised, then 2·atan2).
    let text = "PERS tooldata gripper := [ TRUE, [[97.4, 0, 223.1], [0.924, 0, 0.383 ,0]],\n  [5, [23, 0, 75], [1, 0, 0, 0], 0, 0, 0]];";
    let found = import_tools(text, Format::Rapid).expect("RAPID");
    assert_eq!(found[0].label, "gripper");
    let pitch = 2.0 * 0.383f64.atan2(0.924).to_degrees();
    let t = import_tool(text, Format::Rapid, "g").expect("RAPID");
    assert_trans(&t, [97.4, 0.0, 223.1, 0.0, pitch, 0.0], "RAPID");
    assert!((pitch - 45.0).abs() < 0.05, "{pitch}");

    // URScript: 100 mm along z, a quarter turn about z.
    let t = import_tool(
        "  set_tcp(p[0.0, 0.0, 0.1, 0.0, 0.0, 1.5707963267948966])  # sensor\n",
        Format::Urscript,
        "u",
    )
    .expect("UR");
    assert_trans(&t, [0.0, 0.0, 100.0, 90.0, 0.0, 0.0], "UR");
}

#[test]
fn several_tools_need_a_choice_and_bad_lines_name_their_line() {
    let config = "DECL FRAME TOOL_DATA[16]\n\
                  TOOL_DATA[1]={X 0.0,Y 0.0,Z 120.0,A 0.0,B 0.0,C 0.0}\n\
                  TOOL_DATA[2]={X 0.0,Y 0.0,Z 0.0,A 0.0,B 0.0,C 0.0}\n\
                  TOOL_DATA[3]={X 5.0,Y 0.0,Z 300.0,A 0.0,B 45.0,C 0.0}\n";
    match import_tool(config, Format::Krl, "x") {
        Err(ImportError::Ambiguous { labels }) => {
            assert_eq!(labels, ["TOOL_DATA[1]", "TOOL_DATA[3]"]);
        }
        other => panic!("expected a choice, got {other:?}"),
    }
    let t = import_tool_select(config, Format::Krl, "x", Some("tool_data[3]")).expect("selected");
    assert!((t.location().position() - Vector3::new(5.0, 0.0, 300.0)).norm() < 1e-12);
    assert!(matches!(
        import_tool_select(config, Format::Krl, "x", Some("TOOL_DATA[9]")),
        Err(ImportError::NoSuchTool { .. })
    ));

    let e = import_tool("\n\nTOOL TRANS(1,2,three)\n", Format::Vplus, "x").expect_err("bad");
    // V+ names are variables: `three` is one the file never sets.
    assert!(
        e.to_string()
            .starts_with("line 3: `three` is not set in this file"),
        "{e}"
    );
    let e = import_tool("# nothing here\n", Format::Urscript, "x").expect_err("none");
    assert!(matches!(e, ImportError::NotFound { .. }), "{e}");
    let e = import_tool("set_tcp(p[0,0,0.1])", Format::Urscript, "x").expect_err("short");
    assert!(e.to_string().contains("6 values"), "{e}");
    assert!(matches!(
        import_tool("a,b\n1,2\n", Format::Csv, "x"),
        Err(ImportError::Unsupported { .. })
    ));
}

#[test]
fn golden_files() {
    let dir = golden_dir();
    let tool = ToolFile::load(&dir.join("input.tool.json")).expect("golden tool loads");
    let path = PathFile::load(&dir.join("input.path.json")).expect("golden path loads");
    let update = std::env::var_os("SEAMPILOT_UPDATE_GOLDEN").is_some();
    let mut stale = Vec::new();
    for &format in Format::all() {
        for (kind, text) in [
            ("tool", export_tool(&tool, format).expect("tool exports")),
            ("path", export_path(&path, format).expect("path exports")),
        ] {
            let file = dir.join(format!("{kind}.{}", format.extension()));
            if update {
                std::fs::write(&file, &text).expect("writes golden");
                continue;
            }
            let want = std::fs::read_to_string(&file).unwrap_or_else(|e| {
                panic!(
                    "{}: {e} (SEAMPILOT_UPDATE_GOLDEN=1 makes it)",
                    file.display()
                )
            });
            if want != text {
                stale.push(file.display().to_string());
            }
        }
    }
    assert!(
        stale.is_empty(),
        "exports differ from the golden files: {stale:?}"
    );
}
