//! The ablation's charts: MOTA and IDF1 of each variant, mean over seeds with every seed's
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

/// One variant's scores against the frame rate: (frames per second, score) per run.
pub struct RateSeries {
    pub variant: String,
    pub mota: Vec<(f64, f64)>,
    pub idf1: Vec<(f64, f64)>,
}

/// Per variant a line through the mean score at each frame rate (MOTA solid, IDF1 dashed),
/// a dot per seed.
pub fn draw_frame_rate_chart(series: &[RateSeries], title: &str, out: &Path) -> anyhow::Result<()> {
    let root = BitMapBackend::new(out, (900, 560)).into_drawing_area();
    drawing("the background", root.fill(&WHITE))?;
    let all = || series.iter().flat_map(|s| s.mota.iter().chain(&s.idf1));
    let top_rate = all().map(|p| p.0).fold(1.0f64, f64::max) * 1.08;
    let lowest = all().map(|p| p.1).fold(0.0f64, f64::min);
    let mut chart = drawing(
        "the axes",
        ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..top_rate, lowest.min(0.0)..1.0),
    )?;
    drawing(
        "the grid",
        chart
            .configure_mesh()
            .x_desc("frames per second")
            .y_desc("score (1 m on the ground)")
            .draw(),
    )?;
    let palette = [
        RGBColor(52, 101, 164),
        RGBColor(204, 0, 0),
        RGBColor(78, 154, 6),
        RGBColor(117, 80, 123),
        RGBColor(193, 125, 17),
    ];
    for (i, s) in series.iter().enumerate() {
        let colour = palette[i % palette.len()];
        for (metric, points, dashed) in [("MOTA", &s.mota, false), ("IDF1", &s.idf1, true)] {
            // The mean at each rate, rates ascending.
            let mut rates: Vec<f64> = points.iter().map(|p| p.0).collect();
            rates.sort_by(f64::total_cmp);
            rates.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
            let means: Vec<(f64, f64)> = rates
                .iter()
                .map(|&r| {
                    let at: Vec<f64> = points.iter().filter(|p| (p.0 - r).abs() < 1e-9).map(|p| p.1).collect();
                    (r, mean(&at))
                })
                .collect();
            let style = colour.stroke_width(2);
            let label = format!("{} {metric}", s.variant);
            if dashed {
                let dashes = DashedLineSeries::new(means.iter().copied(), 8, 5, style);
                drawing("a line", chart.draw_series(dashes))?
                    .label(label)
                    .legend(move |(x, y)| {
                        PathElement::new(
                            vec![(x, y), (x + 8, y), (x + 12, y), (x + 20, y)],
                            colour.stroke_width(1),
                        )
                    });
            } else {
                drawing(
                    "a line",
                    chart.draw_series(LineSeries::new(means.iter().copied(), style)),
                )?
                .label(label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
            }
            drawing(
                "the seeds",
                chart.draw_series(points.iter().map(|&p| Circle::new(p, 3, colour.mix(0.6).filled()))),
            )?;
        }
    }
    drawing(
        "the legend",
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw(),
    )?;
    drawing("the chart", root.present())
}
