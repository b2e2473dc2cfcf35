//! `index.html` of a `biped walk` output directory: the animation, the filmstrip, the plots and
//! the summary on one page that any browser opens from the file system.

/// What the page shows besides the pictures.
pub struct Page<'a> {
    pub title: String,
    /// "optimal and verified", or what fails.
    pub status: &'a str,
    pub verified: bool,
    /// (label, value) rows of the summary table.
    pub rows: Vec<(String, String)>,
    /// The verification's failed checks (empty for a verified gait).
    pub failures: Vec<String>,
    /// The chart files (PNG) in the order shown, with captions.
    pub charts: Vec<(String, String)>,
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The page; every picture is referenced relatively (the directory moves as a whole).
pub fn render(p: &Page) -> String {
    let mut rows = String::new();
    for (k, v) in &p.rows {
        rows.push_str(&format!(
            "<tr><th>{}</th><td>{}</td></tr>\n",
            escape(k),
            escape(v)
        ));
    }
    let failures = if p.failures.is_empty() {
        String::new()
    } else {
        let items: String = p
            .failures
            .iter()
            .map(|f| format!("<li>{}</li>", escape(f)))
            .collect();
        format!("<h2>Failed checks</h2>\n<ul class=\"failures\">{items}</ul>\n")
    };
    let charts: String = p
        .charts
        .iter()
        .map(|(file, caption)| {
            format!(
                "<figure><img src=\"{f}\" alt=\"{c}\"><figcaption>{c} (<a href=\"{svg}\">SVG</a>)</figcaption></figure>\n",
                f = escape(file),
                c = escape(caption),
                svg = escape(&file.replace(".png", ".svg"))
            )
        })
        .collect();
    format!(
        r#"<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
body {{ font-family: sans-serif; margin: 24px; color: #222; max-width: 1700px; }}
h1 {{ font-size: 22px; }}
.status {{ font-weight: bold; padding: 4px 10px; border-radius: 4px; color: white; background: {badge}; }}
.top {{ display: flex; gap: 32px; align-items: flex-start; flex-wrap: wrap; }}
table {{ border-collapse: collapse; }}
th {{ text-align: left; padding: 3px 12px 3px 0; font-weight: normal; color: #555; }}
td {{ padding: 3px 0; font-variant-numeric: tabular-nums; }}
figure {{ margin: 12px 0; }}
figure img {{ max-width: 100%; border: 1px solid #ddd; }}
.charts {{ display: grid; grid-template-columns: repeat(auto-fill, minmax(640px, 1fr)); gap: 12px; }}
</style>
</head>
<body>
<h1>{title}</h1>
<p><span class="status" id="status">{status}</span></p>
<div class="top">
<figure id="animation"><img src="walking_animation.svg" alt="the gait, animated"><figcaption>one stride, looped; also as <a href="walking_animation.gif">GIF</a></figcaption></figure>
<table id="summary">
{rows}</table>
</div>
{failures}<figure id="filmstrip"><img src="walking.png" alt="filmstrip"><figcaption>filmstrip (<a href="walking.svg">SVG</a>); data in <a href="gait.json">gait.json</a> and <a href="gait.csv">gait.csv</a></figcaption></figure>
<div class="charts">
{charts}</div>
<script>
// for tests in a headless browser: how many pictures the browser could decode
window.addEventListener("load", () => {{
  const imgs = [...document.images];
  const ok = imgs.filter(i => i.complete && i.naturalWidth > 0).length;
  document.body.dataset.images = ok + "/" + imgs.length;
}});
</script>
</body>
</html>
"#,
        title = escape(&p.title),
        status = escape(p.status),
        badge = if p.verified { "#2a7d2e" } else { "#b3261e" },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_and_references_every_picture() {
        let html = render(&Page {
            title: "a <b> & c".into(),
            status: "fails: x < y",
            verified: false,
            rows: vec![("cost".into(), "1.0".into())],
            failures: vec!["rear impulse <0".into()],
            charts: vec![("torques.png".into(), "joint torques".into())],
        });
        assert!(html.contains("a &lt;b&gt; &amp; c"));
        assert!(html.contains("rear impulse &lt;0"));
        for f in [
            "walking_animation.svg",
            "walking_animation.gif",
            "walking.png",
            "torques.png",
            "torques.svg",
        ] {
            assert!(html.contains(&format!("\"{f}\"")), "{f}");
        }
    }
}
