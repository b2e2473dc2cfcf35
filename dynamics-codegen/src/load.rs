//! A model file by its name: YAML ([`Model::from_yaml`], `parse.rs`), or URDF when it ends in
//! `.urdf` (`urdf.rs`, which converts to the YAML model and parses that).

use crate::model::Model;

impl Model {
    /// Reads and checks a model file: YAML, or URDF when the name ends in `.urdf`.
    pub fn from_file(path: &std::path::Path) -> Result<Model, crate::Error> {
        Model::from_file_with(path, &crate::urdf::UrdfOptions::default())
    }

    /// [`Model::from_file`] with the options a URDF is read with (welded joints, a floating
    /// base); a YAML file ignores them.
    pub fn from_file_with(
        path: &std::path::Path,
        urdf: &crate::urdf::UrdfOptions,
    ) -> Result<Model, crate::Error> {
        let text = std::fs::read_to_string(path).map_err(|e| crate::Error::Io {
            path: path.display().to_string(),
            source: e,
        })?;
        let file = path.display().to_string();
        if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("urdf"))
        {
            return Ok(crate::urdf::model(&text, &file, urdf)?);
        }
        Ok(Model::from_yaml(&text, &file)?)
    }
}
