//! Self-contained HTML pages a person reads without opening a JSON file: `index.html` of
//! `gelcad run` (the design, the model chosen and why, the key numbers, the program's switches,
//! every figure and the animation, the stages and the mold) and of `gelcad compare`.
//!
//! Images are embedded as data URIs and the page loads nothing else, so it opens offline and
//! can be mailed as one file. A short inline script marks on `<body>` how many images decoded
//! (`data-images-loaded`), which the browser test reads.

use std::fmt::Write as _;

use base64::Engine as _;

use super::units::unit_of;
use crate::design::LoadedDesign;
use crate::output::Artifacts;
use crate::sim::SimResult;

/// A stage of `gelcad run` as the page lists it: name, status word, detail.
pub struct StageRow<'a> {
    pub name: &'a str,
    pub status: &'a str,
    pub detail: &'a str,
}

/// Text for HTML: `&`, `<`, `>` and quotes escaped.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

const STYLE: &str = "body{font-family:DejaVu Sans,Helvetica,Arial,sans-serif;max-width:1500px;\
margin:1.5em auto;padding:0 1em;color:#222}h1{margin-bottom:.2em}h2{margin-top:1.6em;\
border-bottom:1px solid #ccc}table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid \
#ccc;padding:.25em .6em;text-align:left;vertical-align:top}td.n{text-align:right;\
font-variant-numeric:tabular-nums}.warn{background:#fff4d6;border:1px solid #e0b040;padding:.5em \
1em}.fail{color:#b00020;font-weight:bold}figure{margin:1em 0}img{max-width:100%;border:1px solid \
#ddd}figcaption{color:#555;font-size:.9em}.best{font-weight:bold;background:#e6f4ea}";

/// Counts the images that decoded into `data-images-loaded` once the page has loaded.
const SCRIPT: &str = "window.addEventListener('load',function(){var i=document.images,n=0;\
for(var k=0;k<i.length;k++){if(i[k].complete&&i[k].naturalWidth>0){n++;}}\
document.body.setAttribute('data-images-loaded',n+'/'+i.length);});";

/// The document around `body`.
pub fn document(title: &str, body: &str) -> Vec<u8> {
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{}</title>\n<style>{STYLE}</style>\n<script>{SCRIPT}</script>\n</head>\n\
         <body>\n{body}</body>\n</html>\n",
        escape(title)
    )
    .into_bytes()
}

/// An `<img>` of `bytes` (PNG, GIF or SVG by `name`'s extension) with a caption.
pub fn figure(name: &str, bytes: &[u8], caption: &str) -> String {
    let mime = match name.rsplit('.').next() {
        Some("gif") => "image/gif",
        Some("svg") => "image/svg+xml",
        _ => "image/png",
    };
    let data = base64::engine::general_purpose::STANDARD.encode(bytes);
    format!(
        "<figure><img src=\"data:{mime};base64,{data}\" alt=\"{}\">\
         <figcaption>{} (<code>{}</code>)</figcaption></figure>\n",
        escape(caption),
        escape(caption),
        escape(name)
    )
}

/// A number as a table shows it: 4 significant digits, integers as integers.
pub fn number(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v == v.trunc() && v.abs() < 1e9 {
        format!("{v:.0}")
    } else if v.abs() >= 1e-3 && v.abs() < 1e5 {
        let digits = (3 - v.abs().log10().floor() as i32).max(0) as usize;
        format!("{v:.digits$}")
    } else {
        format!("{v:.3e}")
    }
}

/// The figures of a run, in reading order, with their captions.
const FIGURES: &[(&str, &str)] = &[
    ("animation.gif", "The run, one frame per snapshot"),
    (
        "snapshots.png",
        "The body at times spread over the run, coloured by height",
    ),
    (
        "snapshots-alpha.png",
        "The same, coloured by the adsorption α",
    ),
    ("series.png", "Observables against time"),
];

/// `index.html` of `gelcad run`: from the design, the stages, the result (when the simulation
/// ran) and the files written.
pub fn run_page(
    loaded: &LoadedDesign,
    stages: &[StageRow<'_>],
    result: Option<&SimResult>,
    files: &Artifacts,
) -> Vec<u8> {
    let d = &loaded.design;
    let mut b = String::new();
    let _ = writeln!(b, "<h1>{}</h1>", escape(&d.name));
    if !d.about.is_empty() {
        let _ = writeln!(b, "<p>{}</p>", escape(&d.about));
    }
    let _ = writeln!(
        b,
        "<p>Design: <code>{}</code>{}</p>",
        escape(&loaded.source),
        if loaded.overrides.is_empty() {
            String::new()
        } else {
            format!(
                "; changed with <code>{}</code>",
                escape(&loaded.overrides.join(" "))
            )
        }
    );
    if stages.iter().any(|s| s.status == "failed") {
        b.push_str("<p class=\"warn fail\">Not every stage completed: see Stages below.</p>\n");
    }
    if let Some(r) = result {
        let _ = writeln!(
            b,
            "<h2>Model</h2>\n<p><b>{}</b> — {}</p>\n<p>{} time steps of {} s, to t = {} s \
             (the wall time is in <code>result.json</code>: the page is the same for the same \
             input).</p>",
            r.model.name(),
            escape(&r.model_reason),
            r.times.len().saturating_sub(1),
            number(r.dt),
            number(r.times.last().copied().unwrap_or(0.0)),
        );
        if !r.warnings.is_empty() {
            b.push_str("<div class=\"warn\"><b>Warnings</b><ul>\n");
            for w in &r.warnings {
                let _ = writeln!(b, "<li>{}</li>", escape(w));
            }
            b.push_str("</ul></div>\n");
        }
        b.push_str(&key_numbers(r));
        b.push_str(&switches(r));
    }
    let figures: Vec<String> = FIGURES
        .iter()
        .filter_map(|(name, caption)| files.get(name).map(|bytes| figure(name, bytes, caption)))
        .chain(
            files
                .names()
                .filter(|n| n.starts_with("field-") && n.ends_with(".png"))
                .map(|n| {
                    let caption = format!("The electrodes' field, {}", n.trim_end_matches(".png"));
                    figure(n, files.get(n).unwrap_or_default(), &caption)
                }),
        )
        .collect();
    if !figures.is_empty() {
        b.push_str("<h2>Figures</h2>\n");
        for f in figures {
            b.push_str(&f);
        }
    }
    b.push_str("<h2>Stages</h2>\n<table><tr><th>stage</th><th>status</th><th>detail</th></tr>\n");
    for s in stages {
        let class = if s.status == "failed" {
            " class=\"fail\""
        } else {
            ""
        };
        let _ = writeln!(
            b,
            "<tr><td>{}</td><td{class}>{}</td><td>{}</td></tr>",
            escape(s.name),
            escape(s.status),
            escape(s.detail)
        );
    }
    b.push_str("</table>\n");
    let molds: Vec<&str> = files.names().filter(|n| n.starts_with("mold/")).collect();
    if !molds.is_empty() {
        b.push_str("<h2>Mold</h2>\n<table><tr><th>file</th><th>bytes</th></tr>\n");
        for n in molds {
            let _ = writeln!(
                b,
                "<tr><td><a href=\"{0}\">{0}</a></td><td class=\"n\">{1}</td></tr>",
                escape(n),
                files.get(n).map_or(0, <[u8]>::len)
            );
        }
        b.push_str("</table>\n<p>Checks and dimensions: <a href=\"mold/mold.json\">mold/mold.json</a>.</p>\n");
    }
    b.push_str(
        "<h2>Files</h2>\n<p><a href=\"result.json\">result.json</a> (every series and \
         snapshot), <a href=\"series.csv\">series.csv</a>, <a href=\"run.json\">run.json</a>; \
         ParaView: <code>snapshots/body.pvd</code>.</p>\n",
    );
    document(&format!("gelcad — {}", d.name), &b)
}

/// The final observables, with the extremes of the ones that move.
fn key_numbers(r: &SimResult) -> String {
    let mut b = String::from(
        "<h2>Key numbers</h2>\n<table><tr><th>observable</th><th>unit</th><th>at the end</th>\
         <th>least</th><th>greatest</th></tr>\n",
    );
    for (name, series) in &r.series {
        let Some(last) = series.last() else { continue };
        let (lo, hi) = super::min_max(series.iter().copied());
        let _ = writeln!(
            b,
            "<tr><td>{}</td><td>{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td>\
             <td class=\"n\">{}</td></tr>",
            escape(name),
            unit_of(name),
            number(*last),
            number(lo),
            number(hi)
        );
    }
    b.push_str("</table>\n");
    b
}

/// The program's step ends and controller decisions.
fn switches(r: &SimResult) -> String {
    if r.switches.is_empty() {
        return String::new();
    }
    let mut b = String::from(
        "<h2>Program</h2>\n<table><tr><th>t [s]</th><th>from step</th><th>to</th><th>cause</th></tr>\n",
    );
    const SHOWN: usize = 40;
    for s in r.switches.iter().take(SHOWN) {
        let _ = writeln!(
            b,
            "<tr><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td>{}</td></tr>",
            number(s.time),
            s.from,
            s.to.map_or("end".to_string(), |t| t.to_string()),
            escape(&s.cause)
        );
    }
    b.push_str("</table>\n");
    if r.switches.len() > SHOWN {
        let _ = writeln!(
            b,
            "<p>… and {} more in <code>result.json</code> (<code>switches</code>).</p>",
            r.switches.len() - SHOWN
        );
    }
    b
}

/// `index.html` of `gelcad compare`: the designs, the table, and the figures (name, bytes,
/// caption).
pub fn compare_page(
    designs: &[&LoadedDesign],
    table: &str,
    figures: &[(&str, &[u8], &str)],
) -> Vec<u8> {
    let names: Vec<&str> = designs.iter().map(|l| l.design.name.as_str()).collect();
    let mut b = format!("<h1>Comparison: {}</h1>\n<ul>\n", escape(&names.join(", ")));
    for l in designs {
        let _ = writeln!(
            b,
            "<li><b>{}</b> — {} (<code>{}</code>; its files in <a href=\"{}/result.json\">{}/</a>)</li>",
            escape(&l.design.name),
            escape(&l.design.about),
            escape(&l.source),
            escape(&l.design.name),
            escape(&l.design.name)
        );
    }
    b.push_str("</ul>\n<h2>Observables</h2>\n");
    b.push_str(table);
    if !figures.is_empty() {
        b.push_str("<h2>Figures</h2>\n");
        for (name, bytes, caption) in figures {
            b.push_str(&figure(name, bytes, caption));
        }
    }
    b.push_str(
        "<h2>Files</h2>\n<p><a href=\"comparison.csv\">comparison.csv</a>, \
         <a href=\"comparison.md\">comparison.md</a> (this table), <a href=\"compare.csv\">\
         compare.csv</a> (every final value).</p>\n",
    );
    document(&format!("gelcad — compare {}", names.join(", ")), &b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_escaped_and_numbers_are_short() {
        assert_eq!(escape("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
        assert_eq!(number(3.0), "3");
        assert_eq!(number(-0.0), "0");
        assert_eq!(number(0.123456), "0.1235");
        assert_eq!(number(12.3456), "12.35");
        assert_eq!(number(1.0e-5), "1.000e-5");
    }
}
