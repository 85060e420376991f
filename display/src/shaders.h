#pragma once
// Internal: GLSL ES 3.00 sources. Variants are selected by #define lines prepended at build time.
// Camera frame everywhere (OpenCV: x right, y down, z forward; the camera at the origin).

namespace headbooth::display::detail::shaders {

inline constexpr const char* kVersion = "#version 300 es\nprecision highp float;\n";

/// Mesh vertex shader. UV_SPACE: position from the UV (irradiance pass of tsd), else projected.
inline constexpr const char* kMeshVs = R"(
layout(location = 0) in vec3 aPos;
layout(location = 1) in vec3 aNormal;
layout(location = 2) in vec2 aUv;
layout(location = 3) in vec4 aTangent;
uniform mat4 uModel;      // head frame -> camera frame (rigid)
uniform mat4 uProj;       // camera frame -> clip
out vec3 vPos;
out vec3 vNormal;
out vec2 vUv;
out vec4 vTangent;
void main() {
    vec4 p = uModel * vec4(aPos, 1.0);
    vPos = p.xyz;
    mat3 r = mat3(uModel);
    vNormal = r * aNormal;
    vTangent = vec4(r * aTangent.xyz, aTangent.w);
    vUv = aUv;
#ifdef UV_SPACE
    gl_Position = vec4(aUv * 2.0 - 1.0, 0.0, 1.0);
#else
    gl_Position = uProj * p;
#endif
}
)";

/// Lighting shared by the fragment shaders: Phong (seed 2 §3.4 [24]) with three lights fixed
/// in the camera frame. Colours in linear light; textures are sRGB and converted.
inline constexpr const char* kLighting = R"(
uniform vec3 uLightDir[3];    // unit, from the surface towards the light
uniform vec3 uLightColor[3];
uniform vec3 uAmbient;
uniform float uSpecular;
uniform float uShininess;
vec3 toLinear(vec3 c) { return pow(c, vec3(2.2)); }
vec3 toSrgb(vec3 c) { return pow(clamp(c, 0.0, 1.0), vec3(1.0 / 2.2)); }
vec3 diffuseLight(vec3 n) {
    vec3 e = uAmbient;
    for (int i = 0; i < 3; ++i) e += uLightColor[i] * max(dot(n, uLightDir[i]), 0.0);
    return e;
}
vec3 specularLight(vec3 n, vec3 v) {
    vec3 s = vec3(0.0);
    for (int i = 0; i < 3; ++i) {
        float nl = dot(n, uLightDir[i]);
        if (nl > 0.0) s += uLightColor[i] * pow(max(dot(reflect(-uLightDir[i], n), v), 0.0), uShininess);
    }
    return uSpecular * s;
}
)";

/// Surface normal, optionally from the tangent-space normal map (R along +u, G along +v, B out).
inline constexpr const char* kNormal = R"(
uniform sampler2D uNormalMap;
vec3 surfaceNormal() {
    vec3 n = normalize(vNormal);
#ifdef NORMAL_MAP
    vec3 t = normalize(vTangent.xyz - n * dot(n, vTangent.xyz));
    vec3 b = cross(n, t) * vTangent.w;
    vec3 m = texture(uNormalMap, vUv).xyz * 2.0 - 1.0;
    n = normalize(t * m.x + b * m.y + n * m.z);
#endif
    return n;
}
)";

inline constexpr const char* kMeshFsHead = R"(
in vec3 vPos;
in vec3 vNormal;
in vec2 vUv;
in vec4 vTangent;
uniform sampler2D uAlbedo;
uniform sampler2D uIrradiance;
uniform float uIrradianceScale;
uniform vec3 uScatter;       // tsd: per-channel share of the blurred irradiance
out vec4 oColor;
)";

/// unlit / phong / normalmap / tsd composite (TSD_COMPOSITE) and the tsd irradiance pass
/// (IRRADIANCE).
inline constexpr const char* kMeshFsMain = R"(
void main() {
#if defined(UNLIT)
    oColor = vec4(texture(uAlbedo, vUv).rgb, 1.0);
#else
    vec3 n = surfaceNormal();
    vec3 v = normalize(-vPos);
  #if defined(IRRADIANCE)
    oColor = vec4(diffuseLight(n) * uIrradianceScale, 1.0);
  #else
    vec3 albedo = toLinear(texture(uAlbedo, vUv).rgb);
    #if defined(TSD_COMPOSITE)
    vec3 e = mix(diffuseLight(n), texture(uIrradiance, vUv).rgb / uIrradianceScale, uScatter);
    #else
    vec3 e = diffuseLight(n);
    #endif
    oColor = vec4(toSrgb(albedo * e + specularLight(n, v)), 1.0);
  #endif
#endif
}
)";

/// Full-screen triangle for the UV-space blur passes.
inline constexpr const char* kFullscreenVs = R"(
out vec2 vUv;
void main() {
    vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
    vUv = p;
    gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
)";

/// Separable Gaussian with per-channel widths as a normalised convolution: uncovered texels
/// (alpha 0) carry no weight, so the blur neither darkens UV island borders nor bleeds the
/// background in. Pass 1 (BLUR_FIRST) writes numerator and denominator to two targets, pass 2
/// blurs both along the other axis and divides.
inline constexpr const char* kBlurFs = R"(
in vec2 vUv;
uniform vec2 uStep;           // UV offset between taps
uniform vec3 uWeights[TAPS + 1];  // per channel, index |i|; TAPS is a compile-time constant
                                  // so the loops unroll (llvmpipe runs them much faster)
#ifdef BLUR_FIRST
uniform sampler2D uSrc;
layout(location = 0) out vec4 oNum;
layout(location = 1) out vec4 oDen;
void main() {
    vec3 num = vec3(0.0), den = vec3(0.0);
    for (int i = -TAPS; i <= TAPS; ++i) {
        vec4 s = texture(uSrc, vUv + float(i) * uStep);
        vec3 w = uWeights[i < 0 ? -i : i] * s.a;
        num += w * s.rgb;
        den += w;
    }
    oNum = vec4(num, 1.0);
    oDen = vec4(den, 1.0);
}
#else
uniform sampler2D uNum;
uniform sampler2D uDen;
out vec4 oColor;
void main() {
    vec3 num = vec3(0.0), den = vec3(0.0);
    for (int i = -TAPS; i <= TAPS; ++i) {
        vec2 uv = vUv + float(i) * uStep;
        vec3 w = uWeights[i < 0 ? -i : i];
        num += w * texture(uNum, uv).rgb;
        den += w * texture(uDen, uv).rgb;
    }
    oColor = vec4(num / max(den, vec3(1e-5)), 1.0);
}
#endif
)";

/// 2D overlay: pixel coordinates (origin top-left), solid colour, RGB image or glyph alpha.
inline constexpr const char* kSpriteVs = R"(
layout(location = 0) in vec2 aPos;
layout(location = 1) in vec2 aUv;
uniform vec2 uViewport;
out vec2 vUv;
void main() {
    vUv = aUv;
    gl_Position = vec4(aPos.x / uViewport.x * 2.0 - 1.0, 1.0 - aPos.y / uViewport.y * 2.0, 0.0, 1.0);
}
)";

inline constexpr const char* kSpriteFs = R"(
in vec2 vUv;
uniform sampler2D uTex;
uniform vec4 uColor;
uniform int uMode;   // 0 solid, 1 image * colour, 2 glyph alpha
out vec4 oColor;
void main() {
    if (uMode == 0) oColor = uColor;
    else if (uMode == 1) oColor = vec4(texture(uTex, vUv).rgb * uColor.rgb, uColor.a);
    else oColor = vec4(uColor.rgb, uColor.a * texture(uTex, vUv).r);
}
)";

}  // namespace headbooth::display::detail::shaders
