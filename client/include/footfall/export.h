/* FOOTFALL_API marks the symbols that libfootfall_client exports. Everything else in the shared
 * library is hidden (-fvisibility=hidden, and gRPC/protobuf are linked privately with their
 * symbols excluded), so an engine that loads it sees only the footfall API. Plain C so that
 * footfall.h can include it. */
#ifndef FOOTFALL_EXPORT_H_
#define FOOTFALL_EXPORT_H_

#if defined(FOOTFALL_CLIENT_STATIC)
#define FOOTFALL_API
#elif defined(_WIN32)
#if defined(FOOTFALL_CLIENT_BUILD)
#define FOOTFALL_API __declspec(dllexport)
#else
#define FOOTFALL_API __declspec(dllimport)
#endif
#else
#define FOOTFALL_API __attribute__((visibility("default")))
#endif

#endif /* FOOTFALL_EXPORT_H_ */
