//! Wall geometry: triangle meshes, mesh files, procedural tester geometry, particle–triangle contact.
