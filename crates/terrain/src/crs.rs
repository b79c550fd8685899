//! Coordinate reference systems, as far as the planner needs them: a name that travels from an
//! input file (LAS, GeoTIFF) or from the user to the outputs (GeoJSON paths, GeoTIFF layers).
//!
//! roughplan never transforms coordinates: it plans in the input's own frame, so a CRS is only
//! carried, compared and written back. An EPSG code is written as a GeoTIFF key (and as
//! GeoJSON's `urn:ogc:def:crs:EPSG::CODE`); a WKT string is kept verbatim.

use crate::TerrainError;

/// A coordinate reference system: an EPSG code or a WKT definition.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Crs {
    /// An EPSG code, e.g. 32723 for WGS 84 / UTM zone 23S.
    Epsg(u32),
    /// A WKT (1 or 2) definition, as found in the file.
    Wkt(String),
}

impl Crs {
    /// The EPSG code, when the CRS is one.
    pub fn epsg(&self) -> Option<u32> {
        match self {
            Crs::Epsg(code) => Some(*code),
            Crs::Wkt(_) => None,
        }
    }

    /// The OGC URN of an EPSG code (`urn:ogc:def:crs:EPSG::32723`), as GeoJSON's named CRS.
    pub fn urn(&self) -> Option<String> {
        self.epsg()
            .map(|code| format!("urn:ogc:def:crs:EPSG::{code}"))
    }
}

impl std::fmt::Display for Crs {
    /// `EPSG:CODE`, or the WKT text.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Crs::Epsg(code) => write!(f, "EPSG:{code}"),
            Crs::Wkt(wkt) => f.write_str(wkt),
        }
    }
}

impl std::str::FromStr for Crs {
    type Err = TerrainError;

    /// `EPSG:CODE` (any case, also the URN `urn:ogc:def:crs:EPSG::CODE`), or a WKT string
    /// (text starting with a WKT keyword and a `[`).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let t = s.trim();
        let upper = t.to_ascii_uppercase();
        let code = upper
            .strip_prefix("EPSG:")
            .or_else(|| upper.strip_prefix("URN:OGC:DEF:CRS:EPSG::"));
        if let Some(code) = code {
            return match code.trim().parse::<u32>() {
                Ok(c) if c > 0 => Ok(Crs::Epsg(c)),
                _ => Err(TerrainError::invalid(
                    "crs",
                    format!("{s:?}"),
                    "EPSG:CODE with a positive integer code, or a WKT definition",
                )),
            };
        }
        let keyword_end = t.find('[').unwrap_or(0);
        let keyword = &t[..keyword_end];
        if keyword_end > 0
            && keyword
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_')
        {
            return Ok(Crs::Wkt(t.to_string()));
        }
        Err(TerrainError::invalid(
            "crs",
            format!("{s:?}"),
            "EPSG:CODE (e.g. EPSG:32723) or a WKT definition such as PROJCS[...] or PROJCRS[...]",
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_epsg_codes_and_wkt_and_rejects_the_rest() {
        assert_eq!("EPSG:32723".parse(), Ok(Crs::Epsg(32723)));
        assert_eq!(" epsg:4326 ".parse(), Ok(Crs::Epsg(4326)));
        assert_eq!("urn:ogc:def:crs:EPSG::2193".parse(), Ok(Crs::Epsg(2193)));
        let wkt = "PROJCS[\"x\",GEOGCS[\"y\"]]";
        assert_eq!(wkt.parse(), Ok(Crs::Wkt(wkt.into())));
        for bad in [
            "", "EPSG:", "EPSG:-3", "EPSG:0", "EPSG:abc", "utm 23S", "[x]",
        ] {
            let err = bad.parse::<Crs>().unwrap_err();
            assert!(
                matches!(err, TerrainError::InvalidParameter { name: "crs", .. }),
                "{bad:?}: {err}"
            );
        }
        assert_eq!(Crs::Epsg(32723).to_string(), "EPSG:32723");
        assert_eq!(
            Crs::Epsg(32723).urn().as_deref(),
            Some("urn:ogc:def:crs:EPSG::32723")
        );
        assert_eq!(Crs::Wkt(wkt.into()).urn(), None);
    }
}
