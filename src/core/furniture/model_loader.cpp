// Catalogue models through Assimp (model_loader.h): OBJ + MTL + textures from the zip, fitted to the
// catalogue size as Sweet Home 3D does (modelRotation first, then the bounding box scaled to width x
// height x depth), in the piece's local frame of catalogue.h.
#include "model_loader.h"

#include <assimp/IOStream.hpp>
#include <assimp/IOSystem.hpp>
#include <assimp/Importer.hpp>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <map>
#include <sstream>

#include <Eigen/LU>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace pose_aware_depth {
namespace furniture_detail {
namespace {

class MemoryStream : public Assimp::IOStream {
 public:
  explicit MemoryStream(std::string data) : data_(std::move(data)) {}
  size_t Read(void* buffer, size_t size, size_t count) override {
    if (size == 0) return 0;
    const size_t n = std::min(size * count, data_.size() - pos_) / size;
    std::memcpy(buffer, data_.data() + pos_, n * size);
    pos_ += n * size;
    return n;
  }
  size_t Write(const void*, size_t, size_t) override { return 0; }
  aiReturn Seek(size_t offset, aiOrigin origin) override {
    size_t to = offset;
    if (origin == aiOrigin_CUR) to = pos_ + offset;
    if (origin == aiOrigin_END) to = data_.size() + offset;
    if (to > data_.size()) return aiReturn_FAILURE;
    pos_ = to;
    return aiReturn_SUCCESS;
  }
  size_t Tell() const override { return pos_; }
  size_t FileSize() const override { return data_.size(); }
  void Flush() override {}

 private:
  std::string data_;
  size_t pos_ = 0;
};

/// The zip as a read-only file system for Assimp. Paths are zip member names.
class ZipIoSystem : public Assimp::IOSystem {
 public:
  explicit ZipIoSystem(const ZipArchive& zip) : zip_(zip) {}
  bool Exists(const char* file) const override { return zip_.exists(file); }
  char getOsSeparator() const override { return '/'; }
  Assimp::IOStream* Open(const char* file, const char* mode) override {
    if (mode && std::strchr(mode, 'w')) return nullptr;
    std::string data, error;
    if (!zip_.read(file, &data, &error)) {
      last_error_ = error;
      return nullptr;
    }
    return new MemoryStream(std::move(data));
  }
  void Close(Assimp::IOStream* stream) override { delete stream; }
  const std::string& lastError() const { return last_error_; }

 private:
  const ZipArchive& zip_;
  std::string last_error_;
};

float srgbToLinear(float c) {
  c = std::min(std::max(c, 0.0f), 1.0f);
  return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

Eigen::Vector3f materialColour(const aiMaterial* m, const char* key, unsigned type, unsigned index,
                               const Eigen::Vector3f& fallback) {
  aiColor3D c;
  if (m->Get(key, type, index, c) != AI_SUCCESS) return fallback;
  return Eigen::Vector3f(srgbToLinear(c.r), srgbToLinear(c.g), srgbToLinear(c.b));
}

std::string folderOf(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? "" : path.substr(0, slash + 1);
}

/// Decodes and reduces a texture; false with *reason set when it does not decode.
bool loadTexture(const ZipArchive& zip, const std::string& member, int max_px, ModelTexture* out,
                 std::string* reason) {
  std::string bytes, error;
  if (!zip.read(member, &bytes, &error)) {
    *reason = "texture " + error;
    return false;
  }
  const cv::Mat raw(1, static_cast<int>(bytes.size()), CV_8UC1, const_cast<char*>(bytes.data()));
  cv::Mat img = cv::imdecode(raw, cv::IMREAD_UNCHANGED);
  if (img.empty() || img.cols <= 0 || img.rows <= 0) {
    *reason = "texture " + ZipArchive::normalise(member) + " does not decode";
    return false;
  }
  if (img.depth() == CV_16U) img.convertTo(img, CV_8U, 1.0 / 257.0);
  if (img.depth() != CV_8U) {
    *reason = "texture " + ZipArchive::normalise(member) + ": unsupported pixel type";
    return false;
  }
  cv::Mat rgba;
  switch (img.channels()) {
    case 1: cv::cvtColor(img, rgba, cv::COLOR_GRAY2RGBA); break;
    case 3: cv::cvtColor(img, rgba, cv::COLOR_BGR2RGBA); break;
    case 4: cv::cvtColor(img, rgba, cv::COLOR_BGRA2RGBA); break;
    default:
      *reason = "texture " + ZipArchive::normalise(member) + ": " + std::to_string(img.channels()) + " channels";
      return false;
  }
  const int side = std::max(rgba.cols, rgba.rows);
  if (side > max_px) {
    const double s = static_cast<double>(max_px) / side;
    cv::resize(rgba, rgba, cv::Size(std::max(1, static_cast<int>(std::lround(rgba.cols * s))),
                                    std::max(1, static_cast<int>(std::lround(rgba.rows * s)))),
               0, 0, cv::INTER_AREA);
  }
  out->width = rgba.cols;
  out->height = rgba.rows;
  out->rgba.assign(rgba.data, rgba.data + rgba.total() * 4);
  out->has_alpha = false;
  for (std::size_t i = 3; i < out->rgba.size(); i += 4)
    if (out->rgba[i] < 128) {
      out->has_alpha = true;
      break;
    }
  return true;
}

}  // namespace

bool loadModelFromZip(const ZipArchive& zip, const CatalogueEntry& e, const AssetLibraryOptions& options,
                      FurnitureModel* out, std::string* reason) {
  const double largest = std::max({e.width_m, e.depth_m, e.height_m});
  if (largest > options.max_piece_size_m) {
    std::ostringstream m;
    m << "catalogue size " << largest << " m is above the limit of " << options.max_piece_size_m << " m";
    *reason = m.str();
    return false;
  }
  const std::string obj = ZipArchive::normalise(e.model);
  Assimp::Importer importer;
  auto* io = new ZipIoSystem(zip);  // owned by the importer
  importer.SetIOHandler(io);
  const aiScene* scene = importer.ReadFile(
      obj, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_PreTransformVertices |
               aiProcess_SortByPType);
  if (!scene) {
    const std::string why = importer.GetErrorString();
    // Assimp refuses an OBJ whose meshes have no faces before we see it.
    if (why.find("No output meshes") != std::string::npos) {
      *reason = "the mesh has no faces (" + why + ")";
      return false;
    }
    *reason = "does not load (" + why + ")";
    if (!io->lastError().empty()) *reason += ": " + io->lastError();
    return false;
  }

  // Bounds after modelRotation (Sweet Home 3D model space: y up, front toward +z).
  const Eigen::Matrix3d& R = e.model_rotation;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = Eigen::Vector3d::Constant(-1e300);
  std::size_t triangles = 0;
  for (unsigned mi = 0; mi < scene->mNumMeshes; ++mi) {
    const aiMesh* mesh = scene->mMeshes[mi];
    std::size_t tri = 0;
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) tri += mesh->mFaces[f].mNumIndices == 3;
    if (tri == 0) continue;
    triangles += tri;
    for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
      const aiVector3D& p = mesh->mVertices[v];
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
        *reason = "mesh '" + std::string(mesh->mName.C_Str()) + "' has non-finite vertices";
        return false;
      }
      const Eigen::Vector3d q = R * Eigen::Vector3d(p.x, p.y, p.z);
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
    }
  }
  if (triangles == 0) {
    *reason = "the mesh has no faces";
    return false;
  }
  if (triangles > options.max_triangles) {
    *reason = std::to_string(triangles) + " triangles, more than the limit of " + std::to_string(options.max_triangles);
    return false;
  }
  const Eigen::Vector3d extent = hi - lo;
  if (std::max({extent.x(), extent.y(), extent.z()}) <= 0.0) {
    *reason = "the mesh has no extent";
    return false;
  }
  // Model space -> local frame: x = width, y = -model z (depth, front at -y), z = model y (height).
  const Eigen::Vector3d size_model(e.width_m, e.height_m, e.depth_m);
  Eigen::Vector3d scale, offset;
  for (int i = 0; i < 3; ++i) {
    // A flat axis (a rug modelled as a plane) keeps zero thickness, centred in its catalogue size.
    scale[i] = extent[i] > 1e-12 ? size_model[i] / extent[i] : 0.0;
    offset[i] = extent[i] > 1e-12 ? -lo[i] * scale[i] : 0.5 * size_model[i];
  }
  Eigen::Matrix3d A;
  A << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  const Eigen::Vector3d centre_shift(-0.5 * e.width_m, 0.5 * e.depth_m, 0.0);  // (x, -z, y) of the offsets
  const Eigen::Matrix3d M = A * scale.asDiagonal() * R;  // positions
  // Normals by the inverse transpose; a flat axis keeps the normal along it.
  Eigen::Vector3d inv_scale;
  for (int i = 0; i < 3; ++i) inv_scale[i] = scale[i] > 0.0 ? 1.0 / scale[i] : 1e6;
  const Eigen::Matrix3d N = A * inv_scale.asDiagonal() * R.inverse().transpose();

  FurnitureModel m;
  m.triangles = triangles;
  std::map<std::string, int> texture_index;
  for (unsigned mi = 0; mi < scene->mNumMaterials; ++mi) {
    const aiMaterial* am = scene->mMaterials[mi];
    ModelMaterial mat;
    aiString name;
    if (am->Get(AI_MATKEY_NAME, name) == AI_SUCCESS) mat.name = name.C_Str();
    mat.diffuse = materialColour(am, AI_MATKEY_COLOR_DIFFUSE, mat.diffuse);
    mat.specular = materialColour(am, AI_MATKEY_COLOR_SPECULAR, Eigen::Vector3f::Zero());
    float shininess = 0.0f, opacity = 1.0f;
    if (am->Get(AI_MATKEY_SHININESS, shininess) == AI_SUCCESS && shininess > 0.0f) mat.shininess = shininess;
    if (am->Get(AI_MATKEY_OPACITY, opacity) == AI_SUCCESS && std::isfinite(opacity)) mat.opacity = opacity;
    aiString tex;
    if (am->GetTexture(aiTextureType_DIFFUSE, 0, &tex) == AI_SUCCESS && tex.length > 0) {
      // Some MTL files name a texture by the modeller's absolute path or with trailing blanks: look
      // for its base name beside the OBJ too. A texture the catalogue does not ship leaves the
      // material its MTL colour (as Sweet Home 3D shows it); one that is there but does not decode
      // skips the model.
      std::string path = tex.C_Str();
      while (!path.empty() && std::isspace(static_cast<unsigned char>(path.back()))) path.pop_back();
      for (char& c : path)
        if (c == '\\') c = '/';
      std::string member = ZipArchive::normalise(path.rfind('/', 0) == 0 ? path : folderOf(obj) + path);
      if (!zip.exists(member)) member = ZipArchive::normalise(folderOf(obj) + path.substr(path.find_last_of('/') + 1));
      if (zip.exists(member)) {
        auto it = texture_index.find(member);
        if (it == texture_index.end()) {
          ModelTexture t;
          if (!loadTexture(zip, member, options.max_texture_px, &t, reason)) return false;
          it = texture_index.emplace(member, static_cast<int>(m.textures.size())).first;
          m.textures.push_back(std::move(t));
        }
        mat.texture = it->second;
      } else {
        ++m.missing_textures;
      }
    }
    m.materials.push_back(mat);
  }
  if (m.materials.empty()) m.materials.emplace_back();

  for (unsigned mi = 0; mi < scene->mNumMeshes; ++mi) {
    const aiMesh* mesh = scene->mMeshes[mi];
    ModelMesh out_mesh;
    out_mesh.material = std::min<int>(static_cast<int>(mesh->mMaterialIndex), static_cast<int>(m.materials.size()) - 1);
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) continue;
      for (int k = 0; k < 3; ++k) {
        if (face.mIndices[k] >= mesh->mNumVertices) {
          *reason = "mesh '" + std::string(mesh->mName.C_Str()) + "' has a face with a vertex index out of range";
          return false;
        }
        out_mesh.indices.push_back(face.mIndices[k]);
      }
    }
    if (out_mesh.indices.empty()) continue;
    out_mesh.positions.reserve(mesh->mNumVertices * 3 + 1);
    for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
      const aiVector3D& p = mesh->mVertices[v];
      const Eigen::Vector3d q = M * Eigen::Vector3d(p.x, p.y, p.z) + A * offset + centre_shift;
      for (int k = 0; k < 3; ++k) out_mesh.positions.push_back(static_cast<float>(q[k]));
    }
    out_mesh.positions.push_back(0.0f);  // padding for Embree's 16-byte vertex loads
    if (mesh->HasNormals()) {
      out_mesh.normals.reserve(mesh->mNumVertices * 3);
      for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
        const aiVector3D& n = mesh->mNormals[v];
        Eigen::Vector3d q = N * Eigen::Vector3d(n.x, n.y, n.z);
        const double len = q.norm();
        q = (std::isfinite(len) && len > 0.0) ? Eigen::Vector3d(q / len) : Eigen::Vector3d(0.0, 0.0, 1.0);
        for (int k = 0; k < 3; ++k) out_mesh.normals.push_back(static_cast<float>(q[k]));
      }
    }
    if (mesh->HasTextureCoords(0)) {
      out_mesh.uvs.reserve(mesh->mNumVertices * 2);
      for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
        const aiVector3D& t = mesh->mTextureCoords[0][v];
        const bool ok = std::isfinite(t.x) && std::isfinite(t.y);
        out_mesh.uvs.push_back(ok ? t.x : 0.0f);
        out_mesh.uvs.push_back(ok ? t.y : 0.0f);
      }
    }
    m.meshes.push_back(std::move(out_mesh));
  }
  *out = std::move(m);
  return true;
}

}  // namespace furniture_detail
}  // namespace pose_aware_depth
