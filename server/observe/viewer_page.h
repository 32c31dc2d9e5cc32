// The viewer's page, built into the binary from server/observe/web/ (viewer_page.cc is generated
// by CMake from viewer_page.cc.in).
#pragma once

namespace footfall::observe {

extern const char kViewerIndexHtml[];  // web/index.html
extern const char kViewerJs[];         // web/viewer.js

}  // namespace footfall::observe
