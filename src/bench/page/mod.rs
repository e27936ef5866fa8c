//! The report page, `report.html`: one self-contained file (inline SVG, CSS
//! and script; nothing is fetched) that a browser opens from disk. It holds
//! the table (sortable by any column, filtered by folder and planner), the
//! charts, one card per result line with its plan animated step by step
//! from the line's `state_after`, and the failed pairs grouped by reason.
//!
//! The geometry (every state's Π(X) included) is computed here and embedded
//! as JSON; `page.js` only draws it, and `page.css` styles it.

mod data;

use std::collections::HashMap;
use std::path::Path;

use data::PageData;
pub use data::PageScene;

use crate::bench::summary::Row;
use crate::report::SolveReport;
use crate::scene::load_scene;

const SCRIPT: &str = include_str!("page.js");
const STYLE: &str = include_str!("page.css");

/// Escapes text for HTML content and attribute values.
fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The page for `lines`, with the table `rows` and `charts` (title and SVG
/// document each); `scenes` maps each line's `scene` to its scene.
pub fn report_page(
    title: &str,
    lines: &[SolveReport],
    rows: &[Row],
    charts: &[(String, String)],
    scenes: &HashMap<String, PageScene>,
) -> String {
    let data = PageData::new(title, lines, rows, scenes);
    // `<` only ever stands inside a JSON string, where `\u003c` means the
    // same: a scene named `</script>` cannot end the block early.
    let json = serde_json::to_string(&data)
        .unwrap_or_else(|_| "{}".into())
        .replace('<', "\\u003c");
    let figures: String = charts
        .iter()
        .map(|(t, svg)| {
            let body = svg.find("<svg").map_or(svg.as_str(), |i| &svg[i..]);
            // The chart draws its own title.
            format!("<figure aria-label=\"{}\">{body}</figure>\n", escape(t))
        })
        .collect();
    let title = escape(title);
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{title}</title>\n<style>\n{STYLE}</style>\n</head>\n<body>\n\
         <header><h1>{title}</h1><nav><a href=\"#table\">Table</a> <a href=\"#charts\">Charts</a> \
         <a href=\"#cards\">Scenes</a> <a href=\"#failures\">Failures</a></nav>\n\
         <div class=\"filters\"><label>folder <select id=\"f-folder\"></select></label> \
         <label>planner <select id=\"f-planner\"></select></label> \
         <label>show <select id=\"f-outcome\"><option value=\"\">all</option>\
         <option value=\"ok\">successes</option><option value=\"fail\">failures</option></select></label> \
         <span id=\"f-count\"></span></div></header>\n\
         <main>\n<section id=\"table\"><h2>Table</h2><div class=\"scroll\"><table id=\"summary\"></table></div></section>\n\
         <section id=\"charts\"><h2>Charts</h2><div class=\"charts\">\n{figures}</div></section>\n\
         <section id=\"cards\"><h2>Scenes and plans</h2><p class=\"hint\">Click a card to play its plan.</p>\
         <div id=\"grid\"></div></section>\n\
         <section id=\"failures\"><h2>Failures, by reason</h2><div id=\"fail-list\"></div></section>\n\
         </main>\n<div id=\"viewer\" hidden></div>\n\
         <script type=\"application/json\" id=\"phpush-data\">{json}</script>\n\
         <script>\n{SCRIPT}</script>\n</body>\n</html>\n"
    )
}

/// The scenes of `lines`, read from their files, for a page made after the
/// run (`merge --report`). A file that cannot be read is left out (its cards
/// say so), and one whose content is not the run's gets a note.
pub fn scenes_of(lines: &[SolveReport]) -> HashMap<String, PageScene> {
    let mut out = HashMap::new();
    for l in lines {
        if out.contains_key(&l.scene) {
            continue;
        }
        let mut scene = match load_scene(Path::new(&l.scene)) {
            Ok(s) => s,
            Err(e) => {
                crate::log::note("report", format!("no picture of {}: {e}", l.scene));
                continue;
            }
        };
        if let Some(t) = l.run.settings.tool {
            scene.arm.tool = t;
        }
        let note = (scene.content_hash() != l.scene_hash).then(|| {
            "the scene file has changed since the run: the picture shows it as it is now".into()
        });
        out.insert(l.scene.clone(), (scene, note));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scene_name_cannot_end_the_data_block_or_the_title() {
        let line: SolveReport =
            serde_json::from_str(include_str!("../../../tests/data/result_line.json")).unwrap();
        let mut scene = load_scene(Path::new("scenes/fig1/fig1.json")).unwrap();
        scene.name = "</script><b>x & \"y\"".into();
        let scenes = HashMap::from([(line.scene.clone(), (scene.clone(), None))]);
        let html = report_page(&scene.name, &[line], &[], &[], &scenes);
        assert!(!html.contains("<b>x"));
        assert!(html.contains("<title>&lt;/script&gt;&lt;b&gt;x &amp; &quot;y&quot;</title>"));
        let start = html.find("id=\"phpush-data\">").unwrap() + "id=\"phpush-data\">".len();
        let end = start + html[start..].find("</script>").unwrap();
        let data: serde_json::Value = serde_json::from_str(&html[start..end]).unwrap();
        assert_eq!(data["scenes"][0]["name"], scene.name.as_str());
        assert_eq!(data["pairs"][0]["scene"], 0);
    }
}
