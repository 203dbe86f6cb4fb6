// Which OSC addresses each rig shape is sent to, in the two forms VR face-tracking software reads today
// (ARCHITECTURE.md, "Streaming conventions"), made from the rig's own name tables:
//
// - Babble: what Project Babble / Baballonia send and VRCFaceTracking's Babble module reads on
//   127.0.0.1:8888. One float per address `/<name>` in Babble's lower camel case, which for the mouth is
//   ARKit's name (`/jawOpen`, `/mouthFunnel`, `/tongueOut`) or, for shapes ARKit lacks, the Unified
//   Expressions name in lower camel case (`/tongueUp`, `/tongueSquish`); cheekPuff and cheekSuck split into
//   `/cheekPuffLeft` and `/cheekPuffRight`, ... Only names the module reads are sent (its 45 mouth names and
//   the eye addresses `/LeftEyeLid` and `/RightEyeLid`, which are the lids' openness: 1 - eyeBlink).
// - VRChat: avatar parameters on 127.0.0.1:9000, `/avatar/parameters/v2/<Unified Expressions name>`, each of
//   a shape's Unified names (browInnerUp sends BrowInnerUpLeft and BrowInnerUpRight).
//
// A shape with no counterpart in a scheme is not sent there; describeOscMapping() lists which.
//
// A mapping file (JSON) changes the defaults shape by shape:
//   {
//     "replace": false,                        // true: shapes the file does not name are not sent
//     "shapes": {
//       "jawOpen": "/jawOpen",                 // one address
//       "cheekPuff": ["/cheekPuffLeft", "/cheekPuffRight"],
//       "eyeBlinkLeft": {"address": "/LeftEyeLid", "scale": -1, "offset": 1},   // sends scale * w + offset
//       "mouthFunnel": [{"address": "/mouthFunnel", "scale": 0.5}, "/funnel"],
//       "visemeAA": null                       // not sent (so is [] or false)
//     }
//   }
#pragma once

#include "core/result.hpp"
#include "rig/rig.hpp"

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace vkface::stream {

enum class OscScheme : std::uint8_t { Babble, VrchatV2 };

constexpr std::uint16_t kBabblePort = 8888;
constexpr std::uint16_t kVrchatPort = 9000;

const char* oscSchemeName(OscScheme scheme); // "babble", "vrchat"
Result<OscScheme> parseOscScheme(std::string_view name);
std::uint16_t defaultOscPort(OscScheme scheme);

struct OscTarget {
    std::string address;
    float scale = 1.0f;
    float offset = 0.0f;
};

struct OscMapping {
    std::array<std::vector<OscTarget>, rig::kShapeCount> shapes; // in rig order; empty: not sent

    std::size_t addressCount() const;
};

// The scheme's mapping from the rig's name tables.
OscMapping defaultOscMapping(OscScheme scheme);

// `base` changed by the mapping file at `path`; an error names the file and the field that is wrong.
Result<OscMapping> loadOscMapping(const std::filesystem::path& path, OscMapping base);
// The same from the file's text; `source` names it in errors.
Result<OscMapping> parseOscMapping(std::string_view json, std::string_view source, OscMapping base);

// A table for people: each shape, the addresses it goes to (with scale and offset where not 1 and 0), then
// the shapes that are not sent.
std::string describeOscMapping(const OscMapping& mapping, std::string_view title);

} // namespace vkface::stream
