//! The ablation's chart: MOTA and IDF1 of each variant, mean over seeds with every seed's
//! value and their spread.

use std::path::Path;

use plotters::prelude::*;

use super::drawing;

/// One variant's scores, one value per seed.
pub struct ChartSeries {
    pub variant: String,
    pub mota: Vec<f64>,
    pub idf1: Vec<f64>,
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// Bars of the mean, a line from the lowest to the highest seed, a dot per seed.
pub fn draw_ablation_chart(series: &[ChartSeries], title: &str, out: &Path) -> anyhow::Result<()> {
    let root = BitMapBackend::new(out, (900, 520)).into_drawing_area();
    drawing("the background", root.fill(&WHITE))?;
    let n = series.len() as f64;
    let lowest = series
        .iter()
        .flat_map(|s| s.mota.iter().chain(&s.idf1))
        .copied()
        .fold(0.0f64, f64::min);
    let mut chart = drawing(
        "the axes",
        ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(15)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..n, lowest.min(0.0)..1.0),
    )?;
    let names: Vec<String> = series.iter().map(|s| s.variant.clone()).collect();
    drawing(
        "the grid",
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(series.len() * 2 + 1)
            .x_label_formatter(&|x| {
                let i = x.floor() as usize;
                if (x - i as f64 - 0.5).abs() < 0.01 && i < names.len() {
                    names[i].clone()
                } else {
                    String::new()
                }
            })
            .y_desc("score (1 m on the ground)")
            .draw(),
    )?;
    let colours = [RGBColor(52, 101, 164), RGBColor(245, 121, 0)];
    for (i, s) in series.iter().enumerate() {
        for (j, (values, colour)) in [(&s.mota, colours[0]), (&s.idf1, colours[1])].into_iter().enumerate() {
            if values.is_empty() {
                continue;
            }
            let x = i as f64 + 0.15 + 0.35 * j as f64;
            let m = mean(values);
            drawing(
                "a bar",
                chart.draw_series(std::iter::once(Rectangle::new(
                    [(x, 0.0), (x + 0.3, m)],
                    colour.mix(0.75).filled(),
                ))),
            )?;
            let (lo, hi) = values
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
            let c = x + 0.15;
            drawing(
                "a spread",
                chart.draw_series(std::iter::once(PathElement::new(
                    vec![(c, lo), (c, hi)],
                    BLACK.stroke_width(2),
                ))),
            )?;
            drawing(
                "the seeds",
                chart.draw_series(values.iter().map(|&v| Circle::new((c, v), 3, BLACK.filled()))),
            )?;
            drawing(
                "a mean",
                chart.draw_series(std::iter::once(Text::new(
                    format!("{:.3}", m),
                    (x, m + 0.02),
                    ("sans-serif", 13).into_font(),
                ))),
            )?;
        }
    }
    drawing(
        "the legend",
        root.draw(&Text::new(
            "blue: MOTA, orange: IDF1 (bars: mean over seeds; dots: each seed; lines: their spread)",
            (70, 500),
            ("sans-serif", 13).into_font(),
        )),
    )?;
    drawing("the chart", root.present())
}
