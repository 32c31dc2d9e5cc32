// tinygltf's implementation, compiled in the fuzz build only (instrumented like our code) in place
// of the packaged libtinygltf.so. Images are never decoded by footfall (gltf_loader.cc installs
// its own image callback), so there is no stb_image here; the default image callbacks, which the
// TinyGLTF constructor names, refuse.
#define TINYGLTF_IMPLEMENTATION
#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#include <tiny_gltf.h>

namespace tinygltf {

bool LoadImageData(Image*, const int, std::string* err, std::string*, int, int,
                   const unsigned char*, int, void*) {
  if (err != nullptr) *err += "images are not decoded in the fuzz build\n";
  return false;
}

bool WriteImageData(const std::string*, const std::string*, const Image*, bool, std::string*,
                    void*) {
  return false;
}

}  // namespace tinygltf
