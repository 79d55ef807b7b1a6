#pragma once
// The five ProLIT glass objects as surfaces of revolution of documented 2D profiles (metres, +y
// up, the base at y = 0, the symmetry axis at x = z = 0). Every mesh is closed, outward-oriented and
// has real wall thickness: an outer surface, an inner surface and a rounded rim; stems and feet are
// solid. Sizes (width x height x depth, cm): wine cup 8.55 x 17.85 x 8.55, tall cup 9.8 x 12.0 x 9.8,
// glass jar 10.49 x 10.69 x 10.49 (LF-DOPE's cuboids), champagne flute 7.0 x 23.0 x 7.0 and bottle
// 6.6 x 14.5 x 6.6 without its cap (15.8 cm tall with the cap, a separate opaque mesh).
#include <prolit/scenes/scene_desc.h>

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace prolit {

struct GlasswareInfo {
  std::string name;          ///< "wine_cup", "tall_cup", "glass_jar", "champagne_flute", "bottle"
  float width, height;       ///< metres, of the glass mesh (bottle without cap)
  float wall;                ///< nominal wall thickness, metres
  std::vector<Vec2f> profile;  ///< closed (radius, height) profile, starts and ends on the axis
};

/// All five objects, in the order above.
const std::vector<GlasswareInfo>& glasswareCatalogue();
/// Looks up one object by name; throws prolit::Error listing the valid names.
const GlasswareInfo& glassware(const std::string& name);
/// The revolved mesh of an object.
MeshData makeGlassware(const std::string& name, int segments = 128);
/// The bottle's screw cap (opaque), in the bottle's frame.
MeshData makeBottleCap(int segments = 128);
/// The mesh an object is labelled as (its instance pixels, its box, its 2D centre): the glass model,
/// plus the cap for the bottle (the cap's pixels carry the bottle's ids). Object frame, metres.
MeshData makeLabelledGlassware(const std::string& name, int segments = 128);

/// Closed profile of a thick-walled vessel: `outer` runs from the axis at the base (radius 0) up to
/// the rim; the cavity starts at outer[cavityStart] (below it the object is solid: foot, stem, thick
/// floor). The inner surface is the outer one offset inwards by `wall` (along the profile normal),
/// the rim is a half-round of diameter `wall`, and the cavity floor is flat.
std::vector<Vec2f> vesselProfile(const std::vector<Vec2f>& outer, size_t cavityStart, float wall);

/// Diameter (largest distance between two points) of the revolved profile, metres: the BOP
/// models_info "diameter". Exact for the surface of revolution and for any even segment count.
double profileDiameter(const std::vector<Vec2f>& profile);
/// The same for several profiles revolved about the same axis (a glass and its cap).
double profileDiameter(const std::vector<std::vector<Vec2f>>& profiles);

/// The profiles an object is labelled as (makeLabelledGlassware): the glass, and for the bottle
/// its cap. Object frame, metres.
std::vector<std::vector<Vec2f>> labelledProfiles(const std::string& name);

/// Profiles whose solids have the same silhouette as the labelled object from every viewpoint,
/// with about half its triangles: each labelled profile's outer part, from the axis at its base to
/// its highest point, closed by a disc there. Exact because every cavity opens only at the top: a
/// line of sight through that disc must leave through the object's wall or floor.
std::vector<std::vector<Vec2f>> silhouetteProfiles(const std::string& name);
/// The silhouette solid: every silhouette profile lathed with `segments` and merged (positions and
/// indices only). Each part is closed. Object frame, metres.
MeshData makeSilhouetteSolid(const std::string& name, int segments);

/// models_info for the catalogue (metres), of the labelled model (the bottle with its cap, as
/// labels, boxes and exports use it): per class name its class_id (catalogue order from 1),
/// diameter_m, min_m, size_m, parts, volume_m3 (of the glass's solid of revolution), wall_m and
/// the continuous symmetry about +y through the origin (BOP symmetries_continuous form).
nlohmann::json glasswareModelsInfo();

/// Volume of the solid of revolution of a closed profile (Pappus, exact for the polyline).
double profileVolume(const std::vector<Vec2f>& profile);

}  // namespace prolit
