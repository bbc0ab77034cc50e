//! glTF 2.0 meshes: `.gltf` (external or data-URI buffers) and `.glb`, through the gltf
//! crate's document model (JSON parsing and index validation); the bytes are read and checked
//! by `gltf_data`.
//!
//! What is read: every primitive of mode TRIANGLES of the meshes in the default scene (scene 0
//! without one; the root nodes without any scene), with its node's world transform (the node
//! hierarchy of matrices or translation·rotation·scale); POSITION, NORMAL and the texture
//! coordinates of the base colour texture (TEXCOORD_0 unless it names another set), v flipped
//! to octoray's bottom-up convention; indices of any width, or none. Materials: the base
//! colour factor scales the default diffuse and ambient colours (as a TOML `color` does), and
//! the base colour texture becomes a modulating texture. Everything else is ignored.

use crate::formats::file_bytes::map_file;
use crate::formats::gltf_data::{Buffers, Elements, split_glb};
use crate::formats::input::strip_bom;
use crate::formats::mesh::{self, Corners};
use crate::formats::texture_io::{Texels, decode_texels, read_texels};
use crate::scene::{InputFile, Material, SceneBuilder, TextureMode, limits};
use crate::{Error, Result};
use glam::{Affine3A, Mat4, Vec2, Vec3};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// One triangle primitive, in its mesh's own coordinates.
struct Primitive {
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
    uvs: Vec<Vec2>,
    tris: Vec<[u32; 3]>,
    material: Option<usize>,
}

/// A glTF material mapped to octoray's, and the texture it uses (index into `textures`).
struct MappedMaterial {
    material: Material,
    texture: Option<usize>,
}

/// A glTF file read and parsed, to be added to a scene any number of times ([`add_gltf`]).
pub struct GltfFile {
    path: PathBuf,
    primitives: Vec<Primitive>,
    /// (primitive, its node's world transform, the node), in scene order.
    instances: Vec<(usize, Affine3A, usize)>,
    /// By glTF material index; empty when materials were not read.
    materials: Vec<Option<MappedMaterial>>,
    textures: Vec<(String, Texels)>,
    /// Every file read: the glTF file, its external images and buffers, each with the digest
    /// of its bytes.
    inputs: Vec<InputFile>,
    /// Primitives of other modes (points, lines, strips, fans), ignored.
    skipped: usize,
}

/// Reads and parses the glTF file at `path` (and its buffers; with `read_materials`, its base
/// colours and textures). Errors name the file and the object at fault.
pub fn parse_gltf(path: &Path, read_materials: bool) -> Result<GltfFile> {
    let bytes = map_file(path)?;
    let (json, bin) = split_glb(&bytes, path)?;
    // glTF forbids writers a byte-order mark and lets readers ignore one: it is skipped (and
    // JSON positions count from the character after it).
    let json = strip_bom(json);
    let root: gltf::json::Root = gltf::json::deserialize::from_slice(json).map_err(|e| {
        // serde_json's message ends with its own "at line L column C".
        let text = e.to_string();
        let text = text.split(" at line ").next().unwrap_or(&text);
        let msg = format!("bad glTF JSON: {text}");
        if bytes.starts_with(b"glTF") {
            Error::file(path, msg)
        } else {
            Error::at(path, e.line(), Some(e.column()), msg)
        }
    })?;
    check_position_indices(&root, path)?;
    let doc = gltf::Document::from_json(root).map_err(|e| match e {
        gltf::Error::Validation(errors) => {
            let all: Vec<String> = errors.iter().map(|(p, e)| format!("{p}: {e}")).collect();
            Error::file(path, format!("invalid glTF: {}", all.join("; ")))
        }
        other => Error::file(path, format!("invalid glTF: {other}")),
    })?;
    let buffers = Buffers::new(path, &doc, bin);
    let mut file = GltfFile {
        path: path.to_path_buf(),
        primitives: Vec::new(),
        instances: Vec::new(),
        materials: Vec::new(),
        textures: Vec::new(),
        skipped: 0,
        inputs: vec![InputFile::of(path, &bytes)],
    };
    if read_materials {
        read_materials_of(&doc, &buffers, &mut file)?;
    }
    let mut prim_index: HashMap<(usize, usize), usize> = HashMap::new();
    for (node, world) in scene_nodes(&doc, path)? {
        let Some(m) = node.mesh() else { continue };
        for p in m.primitives() {
            if p.mode() != gltf::mesh::Mode::Triangles {
                file.skipped += 1;
                continue;
            }
            let key = (m.index(), p.index());
            let i = match prim_index.get(&key) {
                Some(&i) => i,
                None => {
                    let prim = read_primitive(&buffers, &p, &file, &format!("mesh {} primitive {}", key.0, key.1))?;
                    file.primitives.push(prim);
                    prim_index.insert(key, file.primitives.len() - 1);
                    file.primitives.len() - 1
                }
            };
            file.instances.push((i, world, node.index()));
        }
    }
    file.inputs.extend(buffers.files());
    Ok(file)
}

/// The gltf crate's own validation reads each POSITION accessor by its index unchecked (and
/// panics past the end): checked here first.
fn check_position_indices(root: &gltf::json::Root, path: &Path) -> Result<()> {
    use gltf::json::validation::Checked;
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            let position = prim.attributes.get(&Checked::Valid(gltf::Semantic::Positions));
            if let Some(i) = position.filter(|i| i.value() >= root.accessors.len()) {
                return Err(Error::file(
                    path,
                    format!(
                        "mesh {m} primitive {p}: POSITION accessor {} does not exist (the file has {})",
                        i.value(),
                        root.accessors.len()
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// The nodes of the scene to load, each with its world transform, parents before children.
fn scene_nodes<'a>(doc: &'a gltf::Document, path: &Path) -> Result<Vec<(gltf::Node<'a>, Affine3A)>> {
    let roots: Vec<gltf::Node> = match doc.default_scene().or_else(|| doc.scenes().next()) {
        Some(s) => s.nodes().collect(),
        None => {
            let mut child = vec![false; doc.nodes().len()];
            for n in doc.nodes() {
                for c in n.children() {
                    child[c.index()] = true;
                }
            }
            doc.nodes().filter(|n| !child[n.index()]).collect()
        }
    };
    let no_scene = doc.scenes().next().is_none();
    let mut seen = vec![false; doc.nodes().len()];
    let mut out = Vec::new();
    let mut stack: Vec<(gltf::Node, Affine3A)> = roots.into_iter().rev().map(|n| (n, Affine3A::IDENTITY)).collect();
    while let Some((node, parent)) = stack.pop() {
        if std::mem::replace(&mut seen[node.index()], true) {
            return Err(Error::file(
                path,
                format!("node {} appears twice in the scene's node hierarchy (glTF nodes form trees)", node.index()),
            ));
        }
        let world = parent * local_transform(&node, path)?;
        let children: Vec<gltf::Node> = node.children().collect();
        stack.extend(children.into_iter().rev().map(|c| (c, world)));
        out.push((node, world));
    }
    // Without a scene the roots are the nodes no node names as a child: a node not reached
    // from them is in a cycle (or below one), which would silently drop its meshes.
    if no_scene && let Some(n) = seen.iter().position(|s| !s) {
        return Err(Error::file(
            path,
            format!("node {n} is its own ancestor (its children lead back to it): glTF nodes form trees"),
        ));
    }
    Ok(out)
}

/// A node's transform (its matrix, or translation·rotation·scale): finite, and affine (a
/// matrix's last row 0, 0, 0, 1, as glTF requires); an error names the node.
fn local_transform(node: &gltf::Node, path: &Path) -> Result<Affine3A> {
    let m = node.transform().matrix();
    let n = node.index();
    if m.iter().flatten().any(|v| !v.is_finite()) {
        return Err(Error::file(
            path,
            format!("node {n}: its transform holds a number that is not finite (or beyond 32-bit floats, ±3.4e38)"),
        ));
    }
    // Column-major: the last row is each column's fourth entry.
    let last = [m[0][3], m[1][3], m[2][3], m[3][3]];
    if last != [0.0, 0.0, 0.0, 1.0] {
        return Err(Error::file(
            path,
            format!(
                "node {n}: its matrix is not affine (its last row is {}, {}, {}, {}; glTF requires 0, 0, 0, 1)",
                last[0], last[1], last[2], last[3]
            ),
        ));
    }
    Ok(Affine3A::from_mat4(Mat4::from_cols_array_2d(&m)))
}

/// Vec3 elements of an accessor that must be float VEC3 (POSITION, NORMAL).
fn vec3s(e: &Elements, what: &str, path: &Path) -> Result<Vec<Vec3>> {
    if e.dims != 3 || e.component != gltf::accessor::DataType::F32 {
        return Err(Error::file(path, format!("{what}: expected float VEC3 elements")));
    }
    Ok((0..e.count).map(|k| Vec3::new(e.float(k, 0), e.float(k, 1), e.float(k, 2))).collect())
}

fn read_primitive(buffers: &Buffers, p: &gltf::Primitive, file: &GltfFile, label: &str) -> Result<Primitive> {
    use gltf::Semantic;
    let path = file.path.as_path();
    let fail = |msg: String| Error::file(path, format!("{label}: {msg}"));
    let Some(pos) = p.get(&Semantic::Positions) else {
        return Err(fail("no POSITION attribute".into()));
    };
    let what = format!("POSITION of {label}");
    let positions = vec3s(&buffers.accessor(&pos, &what)?, &format!("accessor {} ({what})", pos.index()), path)?;
    let n = positions.len();
    let same_count = |a: &gltf::Accessor, name: &str| {
        if a.count() == n { Ok(()) } else { Err(fail(format!("{name} has {} elements, POSITION {n}", a.count()))) }
    };
    let normals = match p.get(&Semantic::Normals) {
        None => Vec::new(),
        Some(a) => {
            same_count(&a, "NORMAL")?;
            let what = format!("NORMAL of {label}");
            vec3s(&buffers.accessor(&a, &what)?, &format!("accessor {} ({what})", a.index()), path)?
        }
    };
    // The texture coordinate set of the material's base colour texture, 0 without one.
    let texture = p.material().pbr_metallic_roughness().base_color_texture();
    let set = texture.as_ref().map_or(0, |t| t.tex_coord());
    let uvs = match p.get(&Semantic::TexCoords(set)) {
        None if texture.is_some() && !file.materials.is_empty() => {
            return Err(fail(format!(
                "its material's base colour texture reads TEXCOORD_{set}, which the primitive does not have"
            )));
        }
        None => Vec::new(),
        Some(a) => {
            same_count(&a, &format!("TEXCOORD_{set}"))?;
            let what = format!("TEXCOORD_{set} of {label}");
            let e = buffers.accessor(&a, &what)?;
            use gltf::accessor::DataType as D;
            let ok = e.dims == 2 && (e.component == D::F32 || (e.normalized && matches!(e.component, D::U8 | D::U16)));
            if !ok {
                return Err(Error::file(
                    path,
                    format!(
                        "accessor {} ({what}): expected VEC2 of floats or normalised unsigned bytes or shorts",
                        a.index()
                    ),
                ));
            }
            // glTF's v runs down from the image's top, octoray's up from its bottom.
            (0..e.count).map(|k| Vec2::new(e.float(k, 0), 1.0 - e.float(k, 1))).collect()
        }
    };
    let bad = |name: &str, k: usize| fail(format!("{name} element {k} is not finite"));
    if let Some(k) = positions.iter().position(|v| !v.is_finite()) {
        return Err(bad("POSITION", k));
    }
    if let Some((_, msg)) =
        positions.iter().enumerate().find_map(|(k, &v)| limits::point_error(format_args!("POSITION element {k}"), v))
    {
        return Err(fail(msg));
    }
    if let Some(k) = normals.iter().position(|v| !v.is_finite()) {
        return Err(bad("NORMAL", k));
    }
    if let Some(k) = uvs.iter().position(|v| !v.is_finite()) {
        return Err(bad(&format!("TEXCOORD_{set}"), k));
    }
    let tris = match p.indices() {
        None => (0..n as u32 / 3).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]).collect(),
        Some(a) => {
            let what = format!("indices of {label}");
            let e = buffers.accessor(&a, &what)?;
            use gltf::accessor::DataType as D;
            if e.dims != 1 || !matches!(e.component, D::U8 | D::U16 | D::U32) {
                return Err(Error::file(
                    path,
                    format!("accessor {} ({what}): expected unsigned integer scalars", a.index()),
                ));
            }
            let index = |k: usize| {
                let i = e.uint(k, 0);
                if i < n as u64 {
                    Ok(i as u32)
                } else {
                    Err(Error::file(
                        path,
                        format!(
                            "accessor {} ({what}): index {i} (element {k}) out of range: POSITION has {n} elements",
                            a.index()
                        ),
                    ))
                }
            };
            (0..e.count / 3)
                .map(|t| Ok([index(3 * t)?, index(3 * t + 1)?, index(3 * t + 2)?]))
                .collect::<Result<_>>()?
        }
    };
    let material = p.material().index().filter(|_| !file.materials.is_empty());
    Ok(Primitive { positions, normals, uvs, tris, material })
}

/// Maps every material to octoray's and decodes the images their base colour textures use.
fn read_materials_of(doc: &gltf::Document, buffers: &Buffers, file: &mut GltfFile) -> Result<()> {
    let path = file.path.clone();
    let mut images: HashMap<usize, usize> = HashMap::new();
    for m in doc.materials() {
        let i = m.index().unwrap_or(0);
        let pbr = m.pbr_metallic_roughness();
        let [r, g, b, _] = pbr.base_color_factor();
        let color = Vec3::new(r, g, b);
        if !color.is_finite() || color.min_element() < 0.0 {
            return Err(Error::file(
                &path,
                format!("material {i}: baseColorFactor must be finite and >= 0, found {color}"),
            ));
        }
        let d = Material::default();
        let name = m.name().map_or_else(|| format!("gltf material {i}"), str::to_string);
        let material = Material { name, ambient: d.ambient * color, diffuse: d.diffuse * color, ..d };
        let texture = match pbr.base_color_texture() {
            None => None,
            Some(info) => {
                let image = info.texture().source();
                let k = image.index();
                Some(match images.get(&k) {
                    Some(&t) => t,
                    None => {
                        let texels = read_image(doc, buffers, &image, &path, &mut file.inputs)?;
                        let name = image.name().map_or_else(|| format!("gltf image {k}"), str::to_string);
                        file.textures.push((name, texels));
                        images.insert(k, file.textures.len() - 1);
                        file.textures.len() - 1
                    }
                })
            }
        };
        file.materials.push(Some(MappedMaterial { material, texture }));
    }
    if file.materials.is_empty() {
        // A marker that materials were read: primitives without one use the default.
        file.materials.push(None);
    }
    Ok(())
}

/// Decodes an image: from a buffer view, a data URI or a file (recorded in `inputs`). The JSON
/// is read here, not through `gltf::Image::source`, which panics on an image with neither a
/// `uri` nor a `bufferView` (and on a `bufferView` without a `mimeType`: the bytes tell PNG
/// from JPEG, so none is needed).
fn read_image(
    doc: &gltf::Document,
    buffers: &Buffers,
    image: &gltf::Image,
    path: &Path,
    inputs: &mut Vec<InputFile>,
) -> Result<Texels> {
    let what = format!("image {}", image.index());
    let in_gltf = |e: Error| Error::file(path, format!("{what}: {}", e.msg));
    let json = &doc.as_json().images[image.index()];
    match (&json.buffer_view, json.uri.as_deref()) {
        (Some(view), _) => {
            // The index was validated with the document.
            let view = doc.views().nth(view.value()).ok_or_else(|| in_gltf(Error::msg("no such buffer view")))?;
            decode_texels(buffers.view(&view)?, path).map_err(in_gltf)
        }
        (None, Some(uri)) if uri.starts_with("data:") => {
            decode_texels(&buffers.uri_bytes(uri, &what)?, path).map_err(in_gltf)
        }
        (None, Some(uri)) => {
            let file = buffers.uri_path(uri, &what)?;
            let texels = read_texels(&file)
                .map_err(|e| Error::file(path, format!("{what}: cannot load texture `{uri}`: {e}")))?;
            inputs.push(texels.source.clone());
            Ok(texels)
        }
        (None, None) => Err(Error::file(path, format!("{what} has neither a `uri` nor a `bufferView`"))),
    }
}

impl GltfFile {
    /// The node instances of primitives one placement makes.
    pub fn instance_count(&self) -> u64 {
        self.instances.len() as u64
    }

    /// What one placement adds to a scene: every node's instance of its primitives.
    pub fn placed_size(&self) -> mesh::PlacedSize {
        self.instances.iter().fold(mesh::PlacedSize::default(), |a, &(p, _, _)| {
            let prim = &self.primitives[p];
            let n = |v: usize| v as u64;
            a.plus(mesh::PlacedSize {
                triangles: n(prim.tris.len()),
                positions: n(prim.positions.len()),
                normals: n(prim.normals.len()),
                uvs: n(prim.uvs.len()),
            })
        })
    }
}

/// Adds a parsed glTF file to `builder` (see [`mesh::add`]): each primitive instance under
/// `transform` times its node's world transform; materials and textures added on first use.
pub fn add_gltf(f: &GltfFile, builder: &mut SceneBuilder, transform: Affine3A, material: Option<u32>) -> Result<()> {
    let instances = match f.instances.len() {
        1 => "its 1 mesh instance".to_string(),
        n => format!("its {n} node instances of meshes"),
    };
    mesh::reserve_placements(builder, &f.path, &instances, f.placed_size())?;
    for input in &f.inputs {
        builder.add_input(input.clone());
    }
    if f.skipped > 0 {
        let s = if f.skipped == 1 { "" } else { "s" };
        builder.warn(format!(
            "{}: {} primitive{s} of a mode other than TRIANGLES ignored",
            f.path.display(),
            f.skipped
        ));
    }
    let mut mapped: Vec<Option<u32>> = vec![None; f.materials.len()];
    let mut default_material = None;
    for &(p, world, node) in &f.instances {
        let prim = &f.primitives[p];
        let mat = match (material, prim.material.and_then(|m| f.materials.get(m)).and_then(Option::as_ref)) {
            (Some(m), _) => m,
            (None, Some(mm)) => {
                let i = prim.material.unwrap_or(0);
                match mapped[i] {
                    Some(m) => m,
                    None => {
                        let mut m = mm.material.clone();
                        if let Some(t) = mm.texture {
                            // One texture for the scene, however often the file is placed.
                            let (name, texels) = &f.textures[t];
                            let source = PathBuf::from(format!("{}#texture {t}", f.path.display()));
                            let idx = builder.texture_from(&source, TextureMode::Modulate, || {
                                Ok((texels.clone().into_texture(name, TextureMode::Modulate), None))
                            })?;
                            m.texture = Some(idx);
                        }
                        let m = builder.add_material(m);
                        mapped[i] = Some(m);
                        m
                    }
                }
            }
            (None, None) => *default_material.get_or_insert_with(|| builder.add_material(Material::default())),
        };
        let at_node = |e: Error| Error { msg: format!("node {node}: {}", e.msg), ..e };
        let base = mesh::add_vertices(builder, &f.path, transform * world, &prim.positions, &prim.normals, &prim.uvs)
            .map_err(at_node)?;
        let corners = |empty: bool| if empty { Corners::None } else { Corners::Positions };
        let (normals, uvs) = (corners(prim.normals.is_empty()), corners(prim.uvs.is_empty()));
        mesh::add_triangles(builder, base, &prim.tris, normals, uvs, mat);
    }
    Ok(())
}
