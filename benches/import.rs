//! Benchmarks of the tool importers on files of 100 000 definitions (issue 16:
//! under a second each, `--select` picking one). Results in `docs/benchmarks.md`.

#![allow(missing_docs)] // criterion's macros generate undocumented items

use std::fmt::Write as _;
use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use seampilot::files::export::Format;
use seampilot::files::import::{choose, import_tools};

const N: u32 = 100_000;

/// `N` definitions, the `i`-th at x = i / 1000 mm.
fn many(format: Format) -> String {
    let mut s = String::new();
    for i in 0..N {
        let x = f64::from(i) / 1000.0;
        let _ = match format {
            Format::Vplus => writeln!(s, "SET t{i} = TRANS({x},0,100,0,0,0)"),
            Format::Krl => writeln!(s, "TOOL_DATA[{i}]={{X {x},Y 0,Z 100,A 0,B 0,C 0}}"),
            Format::Rapid => writeln!(
                s,
                "PERS tooldata t{i}:=[TRUE,[[{x},0,100],[1,0,0,0]],[1,[0,0,1],[1,0,0,0],0,0,0]];"
            ),
            _ => writeln!(s, "set_tcp(p[{},0,0.1,0,0,0])", x / 1000.0),
        };
    }
    s
}

fn import_100k(c: &mut Criterion) {
    let mut g = c.benchmark_group("import 100 000 definitions + select one");
    g.sample_size(10);
    for (format, label) in [
        (Format::Vplus, "t54321"),
        (Format::Krl, "TOOL_DATA[54321]"),
        (Format::Rapid, "t54321"),
        (Format::Urscript, "set_tcp (line 54322)"),
    ] {
        let text = many(format);
        g.bench_function(format.name(), |b| {
            b.iter(|| {
                let found = import_tools(black_box(&text), format).map_err(|e| e.to_string());
                found.and_then(|f| {
                    choose(&f, Some(label))
                        .map(|t| t.location)
                        .map_err(|e| e.to_string())
                })
            });
        });
    }
    g.finish();
}

criterion_group!(benches, import_100k);
criterion_main!(benches);
