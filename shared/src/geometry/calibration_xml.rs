//! The PETS 2009 calibration files (Tsai model, Reg Willson's XML layout): reading them into a
//! [`TsaiCamera`] and writing one back.

use std::path::{Path, PathBuf};

use thiserror::Error;

use super::tsai::{TsaiCamera, TsaiExtrinsic, TsaiGeometry, TsaiIntrinsic};

/// Why a calibration file could not be read; every variant names the file and, where it
/// applies, the line.
#[derive(Debug, Error)]
pub enum CalibrationError {
    #[error("{path}: cannot read calibration{hint}", hint = crate::data_paths::how_to_get(.path, .source))]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{path}:{line}:{column}: malformed XML: {message}")]
    Xml {
        path: PathBuf,
        line: u32,
        column: u32,
        message: String,
    },
    #[error("{path}: root element is <{found}>, expected <Camera>")]
    NotACamera { path: PathBuf, found: String },
    #[error("{path}: missing <{element}> element")]
    MissingElement { path: PathBuf, element: &'static str },
    #[error("{path}:{line}: <{element}> has no attribute `{attribute}`")]
    MissingAttribute {
        path: PathBuf,
        line: u32,
        element: &'static str,
        attribute: &'static str,
    },
    #[error("{path}:{line}: <{element} {attribute}=\"{value}\"> is not a finite number")]
    BadNumber {
        path: PathBuf,
        line: u32,
        element: &'static str,
        attribute: &'static str,
        value: String,
    },
    #[error("{path}:{line}: {reason}")]
    Invalid { path: PathBuf, line: u32, reason: String },
}

/// Parses a calibration document; `path` only names the source in errors.
fn parse(text: &str, path: &Path) -> Result<TsaiCamera, CalibrationError> {
    let doc = roxmltree::Document::parse(text).map_err(|e| {
        let pos = e.pos();
        CalibrationError::Xml {
            path: path.into(),
            line: pos.row,
            column: pos.col,
            message: e.to_string(),
        }
    })?;
    let root = doc.root_element();
    if root.tag_name().name() != "Camera" {
        return Err(CalibrationError::NotACamera {
            path: path.into(),
            found: root.tag_name().name().into(),
        });
    }
    let element = |name: &'static str| {
        root.children()
            .find(|n| n.is_element() && n.tag_name().name() == name)
            .ok_or(CalibrationError::MissingElement {
                path: path.into(),
                element: name,
            })
    };
    let number = |node: roxmltree::Node, element: &'static str, attribute: &'static str| {
        let line = doc.text_pos_at(node.range().start).row;
        let value = node.attribute(attribute).ok_or(CalibrationError::MissingAttribute {
            path: path.into(),
            line,
            element,
            attribute,
        })?;
        match value.trim().parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(CalibrationError::BadNumber {
                path: path.into(),
                line,
                element,
                attribute,
                value: value.into(),
            }),
        }
    };

    let g = element("Geometry")?;
    let geometry = TsaiGeometry {
        width: number(g, "Geometry", "width")?,
        height: number(g, "Geometry", "height")?,
        ncx: number(g, "Geometry", "ncx")?,
        nfx: number(g, "Geometry", "nfx")?,
        dx: number(g, "Geometry", "dx")?,
        dy: number(g, "Geometry", "dy")?,
        dpx: number(g, "Geometry", "dpx")?,
        dpy: number(g, "Geometry", "dpy")?,
    };
    let i = element("Intrinsic")?;
    let intrinsic = TsaiIntrinsic {
        focal: number(i, "Intrinsic", "focal")?,
        kappa1: number(i, "Intrinsic", "kappa1")?,
        cx: number(i, "Intrinsic", "cx")?,
        cy: number(i, "Intrinsic", "cy")?,
        sx: number(i, "Intrinsic", "sx")?,
    };
    let e = element("Extrinsic")?;
    let extrinsic = TsaiExtrinsic {
        tx: number(e, "Extrinsic", "tx")?,
        ty: number(e, "Extrinsic", "ty")?,
        tz: number(e, "Extrinsic", "tz")?,
        rx: number(e, "Extrinsic", "rx")?,
        ry: number(e, "Extrinsic", "ry")?,
        rz: number(e, "Extrinsic", "rz")?,
    };

    let invalid = |node: roxmltree::Node, reason: &str| CalibrationError::Invalid {
        path: path.into(),
        line: doc.text_pos_at(node.range().start).row,
        reason: reason.into(),
    };
    if geometry.width < 1.0 || geometry.height < 1.0 {
        return Err(invalid(g, "image width and height must be at least 1 pixel"));
    }
    if geometry.dpx <= 0.0 || geometry.dpy <= 0.0 {
        return Err(invalid(g, "pixel pitch dpx and dpy must be positive"));
    }
    if intrinsic.focal <= 0.0 || intrinsic.sx <= 0.0 {
        return Err(invalid(i, "focal length and scale factor sx must be positive"));
    }
    let name = root.attribute("name").unwrap_or_default().to_string();
    Ok(TsaiCamera::new(name, geometry, intrinsic, extrinsic))
}

impl TsaiCamera {
    /// Reads a PETS 2009 calibration XML file (`<Camera>` with `<Geometry>`, `<Intrinsic>`,
    /// `<Extrinsic>`).
    pub fn from_xml_file(path: impl AsRef<Path>) -> Result<Self, CalibrationError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| CalibrationError::Io {
            path: path.into(),
            source,
        })?;
        parse(&text, path)
    }

    /// Parses calibration XML held in memory; `source` names it in error messages.
    pub fn from_xml_str(text: &str, source: impl AsRef<Path>) -> Result<Self, CalibrationError> {
        parse(text, source.as_ref())
    }

    /// The calibration in the PETS 2009 XML layout, which [`Self::from_xml_str`] reads back.
    pub fn to_xml(&self) -> String {
        let g = &self.geometry;
        let i = &self.intrinsic;
        let e = &self.extrinsic;
        format!(
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<Camera name=\"{}\">\n\
             \t<Geometry width=\"{}\" height=\"{}\" ncx=\"{:.10e}\" nfx=\"{:.10e}\" dx=\"{:.10e}\" dy=\"{:.10e}\" dpx=\"{:.10e}\" dpy=\"{:.10e}\"/>\n\
             \t<Intrinsic focal=\"{:.10e}\" kappa1=\"{:.10e}\" cx=\"{:.10e}\" cy=\"{:.10e}\" sx=\"{:.10e}\"/>\n\
             \t<Extrinsic tx=\"{:.10e}\" ty=\"{:.10e}\" tz=\"{:.10e}\" rx=\"{:.10e}\" ry=\"{:.10e}\" rz=\"{:.10e}\"/>\n\
             </Camera>\n",
            self.name,
            g.width,
            g.height,
            g.ncx,
            g.nfx,
            g.dx,
            g.dy,
            g.dpx,
            g.dpy,
            i.focal,
            i.kappa1,
            i.cx,
            i.cy,
            i.sx,
            e.tx,
            e.ty,
            e.tz,
            e.rx,
            e.ry,
            e.rz
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"<?xml version="1.0"?>
<Camera name="T">
  <Geometry width="768" height="576" ncx="795" nfx="752" dx="0.00485" dy="0.00465" dpx="0.0051" dpy="0.00465"/>
  <Intrinsic focal="5.5" kappa1="0.005" cx="324" cy="282" sx="1.09"/>
  <Extrinsic tx="800" ty="-3000" tz="35000" rx="2.04" ry="-0.89" rz="-0.43"/>
</Camera>"#;

    fn err(text: &str) -> String {
        parse(text, Path::new("cal.xml")).unwrap_err().to_string()
    }

    #[test]
    fn reads_all_parameters() {
        let cam = parse(GOOD, Path::new("cal.xml")).unwrap();
        assert_eq!(cam.name, "T");
        assert_eq!(cam.geometry.width, 768.0);
        assert_eq!(cam.intrinsic.kappa1, 0.005);
        assert_eq!(cam.extrinsic.rz, -0.43);
    }

    #[test]
    fn malformed_files_name_file_line_and_field() {
        assert!(
            err("<Camera><Geometry").starts_with("cal.xml:1:"),
            "{}",
            err("<Camera><Geometry")
        );
        let missing = GOOD.replace(r#" kappa1="0.005""#, "");
        assert_eq!(err(&missing), "cal.xml:4: <Intrinsic> has no attribute `kappa1`");
        let bad = GOOD.replace(r#"tz="35000""#, r#"tz="3.5e4x""#);
        assert_eq!(err(&bad), "cal.xml:5: <Extrinsic tz=\"3.5e4x\"> is not a finite number");
        let no_extrinsic: String = GOOD.lines().filter(|l| !l.contains("Extrinsic")).collect();
        assert_eq!(err(&no_extrinsic), "cal.xml: missing <Extrinsic> element");
        assert_eq!(err("<Camrea/>"), "cal.xml: root element is <Camrea>, expected <Camera>");
        let zero_focal = GOOD.replace(r#"focal="5.5""#, r#"focal="0""#);
        assert!(err(&zero_focal).contains("focal length"));
    }
}
