//! `ecap-bench cases`: the bundled cases and the user cases under `./cases`.

/// Prints every bundled case and every user case file under `./cases` with its description.
pub fn list() {
    println!("bundled cases:");
    for (name, text) in ecap_scene::bundled::CASES {
        match ecap_scene::parse_any(text, &format!("bundled:{name}")) {
            Ok(c) => println!("  {name:<28} {}", c.description()),
            Err(e) => println!("  {name:<28} INVALID: {e}"),
        }
    }
    let mut user: Vec<_> = std::fs::read_dir("cases")
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .filter(|p| {
            let stem = p.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
            ecap_scene::bundled::find(&stem).is_none()
        })
        .collect();
    user.sort();
    if !user.is_empty() {
        println!("user cases (./cases):");
        for p in user {
            let parsed = ecap_scene::case::read(&p)
                .and_then(|text| ecap_scene::parse_any(&text, &p.display().to_string()));
            match parsed {
                Ok(c) => println!("  {:<28} {}", p.display(), c.description()),
                Err(e) => println!("  {:<28} INVALID: {e}", p.display()),
            }
        }
    }
}
