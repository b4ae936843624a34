// WebGL2 rendering of the skinned sprite: the image as a texture on the posed mesh, or a
// colour per vertex over it (a bone's weight as a heat map, or every bone's colour mixed by
// weight). Positions are image pixels;
// `view` maps them to the canvas: canvasPx = imagePx * scale + offset.

const VERTEX = `#version 300 es
in vec2 a_position;
in vec2 a_uv;
in vec3 a_tint;
uniform vec2 u_canvas;
uniform float u_scale;
uniform vec2 u_offset;
out vec2 v_uv;
out vec3 v_tint;
void main() {
  vec2 px = a_position * u_scale + u_offset;
  gl_Position = vec4(px / u_canvas * 2.0 - 1.0, 0.0, 1.0);
  gl_Position.y = -gl_Position.y;
  v_uv = a_uv;
  v_tint = a_tint;
}`;

const FRAGMENT = `#version 300 es
precision mediump float;
in vec2 v_uv;
in vec3 v_tint;
uniform sampler2D u_image;
uniform float u_heatMix;
out vec4 color;
void main() {
  vec4 texel = texture(u_image, v_uv);
  color = vec4(mix(texel.rgb, v_tint * texel.a, u_heatMix), texel.a);
}`;

function compile(gl, type, source) {
  const shader = gl.createShader(type);
  gl.shaderSource(shader, source);
  gl.compileShader(shader);
  if (!gl.getShaderParameter(shader, gl.COMPILE_STATUS)) throw new Error(`shader: ${gl.getShaderInfoLog(shader)}`);
  return shader;
}

export class SpriteRenderer {
  /** Throws when the browser has no WebGL2. */
  constructor(canvas) {
    const gl = canvas.getContext("webgl2", { premultipliedAlpha: true, alpha: true, antialias: true, preserveDrawingBuffer: true });
    if (!gl) throw Object.assign(new Error("this browser has no WebGL2"), { code: "NO_WEBGL2" });
    this.gl = gl;
    this.canvas = canvas;
    const program = gl.createProgram();
    gl.attachShader(program, compile(gl, gl.VERTEX_SHADER, VERTEX));
    gl.attachShader(program, compile(gl, gl.FRAGMENT_SHADER, FRAGMENT));
    gl.linkProgram(program);
    if (!gl.getProgramParameter(program, gl.LINK_STATUS)) throw new Error(`program: ${gl.getProgramInfoLog(program)}`);
    this.program = program;
    this.loc = {
      position: gl.getAttribLocation(program, "a_position"),
      uv: gl.getAttribLocation(program, "a_uv"),
      tint: gl.getAttribLocation(program, "a_tint"),
      canvas: gl.getUniformLocation(program, "u_canvas"),
      scale: gl.getUniformLocation(program, "u_scale"),
      offset: gl.getUniformLocation(program, "u_offset"),
      heatMix: gl.getUniformLocation(program, "u_heatMix"),
    };
    this.vao = gl.createVertexArray();
    this.buffers = { position: gl.createBuffer(), uv: gl.createBuffer(), tint: gl.createBuffer(), index: gl.createBuffer() };
    this.texture = gl.createTexture();
    this.count = 0;
  }

  /** Uploads the sprite image (an ImageBitmap or canvas), premultiplying its alpha. */
  setImage(source) {
    const gl = this.gl;
    gl.bindTexture(gl.TEXTURE_2D, this.texture);
    gl.pixelStorei(gl.UNPACK_PREMULTIPLY_ALPHA_WEBGL, true);
    gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA, gl.RGBA, gl.UNSIGNED_BYTE, source);
    gl.generateMipmap(gl.TEXTURE_2D);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.LINEAR_MIPMAP_LINEAR);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.LINEAR);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
  }

  /** Sets the mesh topology: UVs and triangle indices (positions come per frame). */
  setMesh({ uvs, indices }) {
    const gl = this.gl;
    gl.bindVertexArray(this.vao);
    gl.bindBuffer(gl.ARRAY_BUFFER, this.buffers.uv);
    gl.bufferData(gl.ARRAY_BUFFER, uvs, gl.STATIC_DRAW);
    gl.enableVertexAttribArray(this.loc.uv);
    gl.vertexAttribPointer(this.loc.uv, 2, gl.FLOAT, false, 0, 0);
    gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, this.buffers.index);
    gl.bufferData(gl.ELEMENT_ARRAY_BUFFER, indices, gl.STATIC_DRAW);
    this.count = indices.length;
    this.setHeat(null, uvs.length / 2);
  }

  /** Per-vertex heat values in 0..1 (dark blue, red, yellow), or null for none. */
  setHeat(heat, vertexCount) {
    if (!heat) return this.setColors(null, vertexCount);
    const colors = new Float32Array(heat.length * 3);
    heat.forEach((t, i) => colors.set(ramp(t), 3 * i));
    this.setColors(colors, heat.length);
  }

  /** Per-vertex RGB colours (3 floats in 0..1 per vertex) over the sprite, or null. */
  setColors(colors, vertexCount) {
    const gl = this.gl;
    gl.bindVertexArray(this.vao);
    gl.bindBuffer(gl.ARRAY_BUFFER, this.buffers.tint);
    gl.bufferData(gl.ARRAY_BUFFER, colors ?? new Float32Array(vertexCount * 3), gl.DYNAMIC_DRAW);
    gl.enableVertexAttribArray(this.loc.tint);
    gl.vertexAttribPointer(this.loc.tint, 3, gl.FLOAT, false, 0, 0);
    this.heatOn = Boolean(colors);
  }

  /** Draws the mesh at `positions` (image pixels) through `view`. */
  draw(positions, view) {
    const gl = this.gl;
    gl.viewport(0, 0, this.canvas.width, this.canvas.height);
    gl.clearColor(0, 0, 0, 0);
    gl.clear(gl.COLOR_BUFFER_BIT);
    if (!this.count) return;
    gl.useProgram(this.program);
    gl.bindVertexArray(this.vao);
    gl.bindBuffer(gl.ARRAY_BUFFER, this.buffers.position);
    gl.bufferData(gl.ARRAY_BUFFER, positions, gl.DYNAMIC_DRAW);
    gl.enableVertexAttribArray(this.loc.position);
    gl.vertexAttribPointer(this.loc.position, 2, gl.FLOAT, false, 0, 0);
    gl.uniform2f(this.loc.canvas, this.canvas.width, this.canvas.height);
    gl.uniform1f(this.loc.scale, view.scale);
    gl.uniform2f(this.loc.offset, view.offsetX, view.offsetY);
    gl.uniform1f(this.loc.heatMix, this.heatOn ? 0.85 : 0);
    gl.activeTexture(gl.TEXTURE0);
    gl.bindTexture(gl.TEXTURE_2D, this.texture);
    gl.enable(gl.BLEND);
    gl.blendFunc(gl.ONE, gl.ONE_MINUS_SRC_ALPHA);
    gl.drawElements(gl.TRIANGLES, this.count, gl.UNSIGNED_INT, 0);
  }
}

/** The heat ramp: dark blue (0) to red (0.5) to yellow (1). */
export function ramp(t) {
  const x = Math.min(1, Math.max(0, t));
  const c = (v) => Math.min(1, Math.max(0, v));
  return [c(2 * x) + 0.05 * (1 - x), c(2 * x - 1) + 0.05 * (1 - x), c(0.5 - x) + 0.2 * (1 - x)];
}

/** A distinct colour per bone index (golden-angle hues), RGB in 0..1. */
export function boneColor(index) {
  const h = ((index * 137.508) % 360) / 60;
  const f = (n) => {
    const k = (n + h) % 6;
    return 0.85 - 0.65 * Math.max(0, Math.min(k, 4 - k, 1));
  };
  return [f(5), f(3), f(1)];
}
