//! Names and WGSL text made at run time, for the `&'static str` fields of specs and shaders.

use std::collections::HashSet;
use std::sync::Mutex;

/// A string that lives as long as the process, the same one for equal strings: node specs name
/// their kinds, ports and parameters with `&'static str`, and a kind loaded at run time gets
/// its names here. Loading the same manifests again (a farm rendering many graphs) adds nothing.
pub fn intern(s: &str) -> &'static str {
    static NAMES: Mutex<Option<HashSet<&'static str>>> = Mutex::new(None);
    let mut names = NAMES.lock().unwrap_or_else(|e| e.into_inner());
    let names = names.get_or_insert_with(HashSet::new);
    if let Some(&known) = names.get(s) {
        return known;
    }
    let leaked: &'static str = Box::leak(s.to_owned().into_boxed_str());
    names.insert(leaked);
    leaked
}
