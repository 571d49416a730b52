//! PETS 2009 annotation XML (CVML-like): `<dataset>` / `<frame number>` / `<objectlist>` /
//! `<object id>` / `<box h w xc yc>`, boxes by centre and size in pixels, frames from 0.

use std::path::Path;

use roxmltree::{Document, Node};

use super::error::AnnotationError;
use super::table::{TrackRow, TrackTable};
use crate::geometry::BBox;

/// Reads a PETS 2009 annotation file; its frame `n` becomes frame `n + 1`.
pub fn read_pets_xml(path: impl AsRef<Path>) -> Result<TrackTable, AnnotationError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|source| AnnotationError::Io {
        path: path.into(),
        source,
    })?;
    parse(&text, path)
}

struct Ctx<'a, 'input> {
    doc: &'a Document<'input>,
    path: &'a Path,
}

impl Ctx<'_, '_> {
    fn line(&self, node: Node) -> u64 {
        self.doc.text_pos_at(node.range().start).row as u64
    }

    fn malformed(&self, node: Node, message: String) -> AnnotationError {
        AnnotationError::Malformed {
            path: self.path.into(),
            line: self.line(node),
            message,
        }
    }

    /// The element children of `node`, each required to be named `expected`.
    fn children<'n>(&self, node: Node<'n, 'n>, expected: &'static str) -> Result<Vec<Node<'n, 'n>>, AnnotationError> {
        let mut out = Vec::new();
        for child in node.children().filter(Node::is_element) {
            if child.tag_name().name() != expected {
                return Err(AnnotationError::UnknownElement {
                    path: self.path.into(),
                    line: self.line(child),
                    element: child.tag_name().name().into(),
                    parent: node.tag_name().name().into(),
                    expected: match expected {
                        "frame" => "<frame>",
                        "objectlist" => "<objectlist>",
                        "object" => "<object>",
                        _ => "<box>",
                    },
                });
            }
            out.push(child);
        }
        Ok(out)
    }

    fn attr(&self, node: Node, name: &str) -> Result<f64, AnnotationError> {
        let tag = node.tag_name().name();
        let value = node
            .attribute(name)
            .ok_or_else(|| self.malformed(node, format!("<{tag}> has no attribute `{name}`")))?;
        value
            .trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| self.malformed(node, format!("<{tag} {name}=\"{value}\"> is not a finite number")))
    }

    fn integer_attr(&self, node: Node, name: &str) -> Result<i64, AnnotationError> {
        let v = self.attr(node, name)?;
        if v.fract() != 0.0 {
            return Err(self.malformed(
                node,
                format!("<{} {name}=\"{v}\"> is not an integer", node.tag_name().name()),
            ));
        }
        Ok(v as i64)
    }
}

pub(super) fn parse(text: &str, path: &Path) -> Result<TrackTable, AnnotationError> {
    let doc = Document::parse(text).map_err(|e| AnnotationError::Malformed {
        path: path.into(),
        line: e.pos().row as u64,
        message: format!("malformed XML: {e}"),
    })?;
    let cx = Ctx { doc: &doc, path };
    let root = doc.root_element();
    if root.tag_name().name() != "dataset" {
        return Err(cx.malformed(
            root,
            format!("root element is <{}>, expected <dataset>", root.tag_name().name()),
        ));
    }
    let mut rows = Vec::new();
    let mut previous: Option<u32> = None;
    for frame_node in cx.children(root, "frame")? {
        let number = cx.integer_attr(frame_node, "number")?;
        if !(0..u32::MAX as i64).contains(&number) {
            return Err(cx.malformed(frame_node, format!("frame number {number} is negative or too large")));
        }
        let frame = number as u32 + 1;
        if let Some(prev) = previous.filter(|&p| p >= frame) {
            return Err(AnnotationError::OutOfOrder {
                path: path.into(),
                line: cx.line(frame_node),
                frame: frame - 1,
                previous: prev - 1,
                for_id: String::new(),
            });
        }
        previous = Some(frame);
        let first_row = rows.len();
        for list in cx.children(frame_node, "objectlist")? {
            for object in cx.children(list, "object")? {
                let id = cx.integer_attr(object, "id")?;
                let boxes = cx.children(object, "box")?;
                let [box_node] = boxes[..] else {
                    return Err(cx.malformed(
                        object,
                        format!("<object id=\"{id}\"> has {} <box> elements, expected 1", boxes.len()),
                    ));
                };
                let (w, h) = (cx.attr(box_node, "w")?, cx.attr(box_node, "h")?);
                if w < 0.0 || h < 0.0 {
                    return Err(cx.malformed(box_node, format!("negative box size {w}x{h}")));
                }
                let bbox = BBox::from_centre(cx.attr(box_node, "xc")?, cx.attr(box_node, "yc")?, w, h);
                if rows[first_row..].iter().any(|r: &TrackRow| r.id == id) {
                    return Err(AnnotationError::Duplicate {
                        path: path.into(),
                        line: cx.line(object),
                        frame: number as u32,
                        id,
                    });
                }
                rows.push(TrackRow::with_box(frame, id, bbox));
            }
        }
    }
    Ok(TrackTable::from_rows(rows))
}

#[cfg(test)]
mod tests {
    use super::*;

    const DOC: &str = r#"<?xml version="1.0"?>
<dataset name="t">
  <frame number="0">
    <objectlist>
      <object id="4"><box h="80" w="30" xc="100" yc="200"/></object>
    </objectlist>
  </frame>
  <frame number="1"><objectlist/></frame>
  <frame number="2">
    <objectlist>
      <object id="4"><box h="80" w="30" xc="102" yc="200"/></object>
    </objectlist>
  </frame>
</dataset>"#;

    fn err(text: &str) -> String {
        parse(text, Path::new("a.xml")).unwrap_err().to_string()
    }

    #[test]
    fn frames_become_one_based_and_boxes_corner_based() {
        let t = parse(DOC, Path::new("a.xml")).unwrap();
        assert_eq!(t.len(), 2);
        assert_eq!(t.rows()[0].frame, 1);
        assert_eq!(t.rows()[0].bbox, Some(BBox::new(85.0, 160.0, 30.0, 80.0)));
        assert_eq!(t.rows()[1].frame, 3);
    }

    #[test]
    fn bad_documents_name_line_and_element() {
        assert_eq!(
            err(&DOC.replace("<objectlist/>", "<objectlist/><comment/>")),
            "a.xml:8: unknown element <comment> inside <frame> (expected <objectlist>)"
        );
        assert_eq!(
            err(&DOC.replace(r#"number="2""#, r#"number="0""#)),
            "a.xml:9: frame 0 comes after frame 1; frames must increase"
        );
        assert_eq!(
            err(&DOC.replace(r#"xc="102""#, r#"xc="a""#)),
            "a.xml:11: <box xc=\"a\"> is not a finite number"
        );
        assert_eq!(
            err(&DOC.replace(r#" h="80" w="30" xc="100""#, r#" w="30" xc="100""#)),
            "a.xml:5: <box> has no attribute `h`"
        );
        assert!(
            err(&DOC.replace("</dataset>", "")).starts_with("a.xml:1: malformed XML"),
            "{}",
            err(&DOC.replace("</dataset>", ""))
        );
        let dup = DOC.replace(r#"<object id="4"><box h="80" w="30" xc="100" yc="200"/></object>"#, r#"<object id="4"><box h="80" w="30" xc="100" yc="200"/></object><object id="4"><box h="8" w="3" xc="1" yc="2"/></object>"#);
        assert_eq!(err(&dup), "a.xml:5: id 4 appears twice in frame 0");
    }
}
