//! A small namespace-aware element tree over quick-xml.
//!
//! modelDescription.xml and SSD files are small and are read once, so a tree is
//! simpler to query than a streaming parser: the readers in [`crate::model_description`]
//! and [`crate::ssp`] walk it like the documents' schemas read. Elements are matched by
//! namespace URI and local name, never by prefix, because SSP tools choose prefixes
//! freely. Text content is dropped: neither format carries data in it.

use anyhow::{Context, Result, anyhow, bail};
use quick_xml::XmlVersion;
use quick_xml::events::{BytesStart, Event};
use quick_xml::name::ResolveResult;
use quick_xml::reader::NsReader;

/// One XML element: its namespace, local name, attributes and child elements.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Element {
    /// Namespace URI, or `None` for an element in no namespace.
    pub namespace: Option<String>,
    /// Local name (without prefix).
    pub name: String,
    /// Attributes as (local name, value), namespace declarations left out.
    pub attributes: Vec<(String, String)>,
    /// Child elements in document order.
    pub children: Vec<Element>,
}

impl Element {
    /// The value of attribute `name`, if present.
    pub fn attr(&self, name: &str) -> Option<&str> {
        self.attributes.iter().find(|(n, _)| n == name).map(|(_, v)| v.as_str())
    }

    /// The value of a required attribute, or an error naming element and attribute.
    pub fn required(&self, name: &str) -> Result<&str> {
        self.attr(name).ok_or_else(|| anyhow!("<{}> has no attribute `{name}`", self.name))
    }

    /// Attribute `name` parsed as a number, if present.
    pub fn attr_f64(&self, name: &str) -> Result<Option<f64>> {
        self.attr(name)
            .map(|v| v.trim().parse::<f64>().with_context(|| format!("<{}> {name}=\"{v}\" is not a number", self.name)))
            .transpose()
    }

    /// Attribute `name` as an xs:boolean (`true`, `false`, `1`, `0`), if present.
    pub fn attr_bool(&self, name: &str) -> Result<Option<bool>> {
        self.attr(name)
            .map(|v| parse_bool(v).ok_or_else(|| anyhow!("<{}> {name}=\"{v}\" is not a boolean", self.name)))
            .transpose()
    }

    /// Whether this element is `name` in namespace `namespace` (`None`: no namespace check).
    pub fn is(&self, namespace: Option<&str>, name: &str) -> bool {
        self.name == name && namespace.is_none_or(|ns| self.namespace.as_deref() == Some(ns))
    }

    /// Child elements called `name` in `namespace` (`None`: any namespace).
    pub fn children_named<'a>(
        &'a self,
        namespace: Option<&'a str>,
        name: &'a str,
    ) -> impl Iterator<Item = &'a Element> + 'a {
        self.children.iter().filter(move |c| c.is(namespace, name))
    }

    /// The first child called `name` in `namespace` (`None`: any namespace).
    pub fn child(&self, namespace: Option<&str>, name: &str) -> Option<&Element> {
        self.children.iter().find(|c| c.is(namespace, name))
    }
}

/// An xs:boolean.
pub fn parse_bool(text: &str) -> Option<bool> {
    match text.trim() {
        "true" | "1" => Some(true),
        "false" | "0" => Some(false),
        _ => None,
    }
}

/// Parse a whole document and return its root element.
pub fn parse(text: &str) -> Result<Element> {
    let mut reader = NsReader::from_str(text);
    // Keep the tree honest: a stray end tag is an error, not silently ignored.
    reader.config_mut().check_end_names = true;
    let mut stack: Vec<Element> = Vec::new();
    let mut root: Option<Element> = None;
    loop {
        let position = reader.buffer_position();
        let (resolved, event) =
            reader.read_resolved_event().with_context(|| format!("malformed XML near byte {position}"))?;
        let namespace = namespace_of(&resolved)?;
        match event {
            Event::Start(start) => stack.push(element(namespace, &start)?),
            Event::Empty(start) => {
                let e = element(namespace, &start)?;
                attach(&mut stack, &mut root, e)?;
            }
            Event::End(_) => {
                let e = stack.pop().ok_or_else(|| anyhow!("unbalanced end tag near byte {position}"))?;
                attach(&mut stack, &mut root, e)?;
            }
            Event::Eof => break,
            _ => {}
        }
    }
    if !stack.is_empty() {
        bail!("XML ends inside <{}>", stack.last().map_or("", |e| e.name.as_str()));
    }
    root.ok_or_else(|| anyhow!("XML document has no root element"))
}

fn namespace_of(resolved: &ResolveResult<'_>) -> Result<Option<String>> {
    match resolved {
        ResolveResult::Bound(ns) => Ok(Some(ns.0.to_string())),
        ResolveResult::Unbound => Ok(None),
        ResolveResult::Unknown(prefix) => bail!("XML prefix `{prefix}` is not declared"),
    }
}

fn element(namespace: Option<String>, start: &BytesStart<'_>) -> Result<Element> {
    let mut attributes = Vec::new();
    for attribute in start.attributes() {
        let attribute = attribute.context("malformed XML attribute")?;
        let key = attribute.key.as_ref();
        if key == "xmlns" || key.starts_with("xmlns:") {
            continue;
        }
        let local = key.rsplit(':').next().unwrap_or(key).to_string();
        let value = attribute.normalized_value(XmlVersion::Implicit1_0).context("malformed XML attribute value")?;
        attributes.push((local, value.into_owned()));
    }
    Ok(Element { namespace, name: start.local_name().as_ref().to_string(), attributes, children: Vec::new() })
}

fn attach(stack: &mut [Element], root: &mut Option<Element>, e: Element) -> Result<()> {
    match stack.last_mut() {
        Some(parent) => parent.children.push(e),
        None if root.is_none() => *root = Some(e),
        None => bail!("XML has a second root element <{}>", e.name),
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resolves_namespaces_not_prefixes() {
        let root = parse(
            r#"<?xml version="1.0"?>
            <a:Root xmlns:a="urn:a" xmlns="urn:default" x="1 &amp; 2">
              <Child b="yes"/>
              <a:Child><Grand/></a:Child>
            </a:Root>"#,
        )
        .unwrap();
        assert!(root.is(Some("urn:a"), "Root"));
        assert_eq!(root.attr("x"), Some("1 & 2"));
        assert_eq!(root.children_named(Some("urn:default"), "Child").count(), 1);
        assert_eq!(root.children_named(None, "Child").count(), 2);
        assert_eq!(root.child(Some("urn:a"), "Child").unwrap().children.len(), 1);
    }

    #[test]
    fn rejects_broken_documents() {
        assert!(parse("<a><b></a>").is_err());
        assert!(parse("<a>").is_err());
        assert!(parse("<p:a/>").is_err());
    }
}
