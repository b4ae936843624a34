// WebGL2 rendering of the skinned sprite: the image as a texture on the posed mesh (and its
// triangle edges as a wireframe), or a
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

const LINE_VERTEX = `#version 300 es
in vec2 a_position;
uniform vec2 u_canvas;
uniform float u_scale;
uniform vec2 u_offset;
void main() {
  vec2 px = a_position * u_scale + u_offset;
  gl_Position = vec4(px / u_canvas * 2.0 - 1.0, 0.0, 1.0);
  gl_Position.y = -gl_Position.y;
}`;

const LINE_FRAGMENT = `#version 300 es
precision mediump float;
uniform vec4 u_color;
out vec4 color;
void main() {
  color = u_color;
}`;

function link(gl, vertex, fragment) {
  const program = gl.createProgram();
  gl.attachShader(program, compile(gl, gl.VERTEX_SHADER, vertex));
  gl.attachShader(program, compile(gl, gl.FRAGMENT_SHADER, fragment));
  gl.linkProgram(program);
  if (!gl.getProgramParameter(program, gl.LINK_STATUS)) throw new Error(`program: ${gl.getProgramInfoLog(program)}`);
  return program;
}

/** Each triangle edge once, as pairs of vertex indices (for gl.LINES). */
export function uniqueEdges(indices) {
  const seen = new Set();
  const out = [];
  for (let t = 0; t + 2 < indices.length; t += 3) {
    for (const [a, b] of [[indices[t], indices[t + 1]], [indices[t + 1], indices[t + 2]], [indices[t + 2], indices[t]]]) {
      const key = a < b ? a * 4294967296 + b : b * 4294967296 + a;
      if (seen.has(key)) continue;
      seen.add(key);
      out.push(a, b);
    }
  }
  return new Uint32Array(out);
}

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
    const program = link(gl, VERTEX, FRAGMENT);
    this.program = program;
    this.lineProgram = link(gl, LINE_VERTEX, LINE_FRAGMENT);
    this.lineLoc = {
      position: gl.getAttribLocation(this.lineProgram, "a_position"),
      canvas: gl.getUniformLocation(this.lineProgram, "u_canvas"),
      scale: gl.getUniformLocation(this.lineProgram, "u_scale"),
      offset: gl.getUniformLocation(this.lineProgram, "u_offset"),
      color: gl.getUniformLocation(this.lineProgram, "u_color"),
    };
    /** Whether drawLayers also draws each layer's triangle edges. */
    this.wireframe = false;
    this.loc = {
      position: gl.getAttribLocation(program, "a_position"),
      uv: gl.getAttribLocation(program, "a_uv"),
      tint: gl.getAttribLocation(program, "a_tint"),
      canvas: gl.getUniformLocation(program, "u_canvas"),
      scale: gl.getUniformLocation(program, "u_scale"),
      offset: gl.getUniformLocation(program, "u_offset"),
      heatMix: gl.getUniformLocation(program, "u_heatMix"),
    };
    this.layers = [];
  }

  /** GPU resources of layer `i` (created on first use). */
  layer(i = 0) {
    const gl = this.gl;
    while (this.layers.length <= i) {
      this.layers.push({
        vao: gl.createVertexArray(),
        buffers: { position: gl.createBuffer(), uv: gl.createBuffer(), tint: gl.createBuffer(), index: gl.createBuffer(), edges: gl.createBuffer() },
        lineVao: gl.createVertexArray(),
        texture: gl.createTexture(),
        count: 0,
        edgeCount: 0,
        heatOn: false,
      });
    }
    return this.layers[i];
  }

  /** Keeps the first `n` layers and frees the rest. */
  setLayerCount(n) {
    const gl = this.gl;
    for (const l of this.layers.splice(n)) {
      gl.deleteVertexArray(l.vao);
      gl.deleteVertexArray(l.lineVao);
      for (const b of Object.values(l.buffers)) gl.deleteBuffer(b);
      gl.deleteTexture(l.texture);
    }
  }

  /** Uploads a layer's image (an ImageBitmap or canvas), premultiplying its alpha. */
  setImage(source, i = 0) {
    const gl = this.gl;
    gl.bindTexture(gl.TEXTURE_2D, this.layer(i).texture);
    gl.pixelStorei(gl.UNPACK_PREMULTIPLY_ALPHA_WEBGL, true);
    gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA, gl.RGBA, gl.UNSIGNED_BYTE, source);
    gl.generateMipmap(gl.TEXTURE_2D);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.LINEAR_MIPMAP_LINEAR);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.LINEAR);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
  }

  /** Sets a layer's mesh topology: UVs and triangle indices (positions come per frame). */
  setMesh({ uvs, indices }, i = 0) {
    const gl = this.gl;
    const l = this.layer(i);
    gl.bindVertexArray(l.vao);
    gl.bindBuffer(gl.ARRAY_BUFFER, l.buffers.uv);
    gl.bufferData(gl.ARRAY_BUFFER, uvs, gl.STATIC_DRAW);
    gl.enableVertexAttribArray(this.loc.uv);
    gl.vertexAttribPointer(this.loc.uv, 2, gl.FLOAT, false, 0, 0);
    gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, l.buffers.index);
    gl.bufferData(gl.ELEMENT_ARRAY_BUFFER, indices, gl.STATIC_DRAW);
    l.count = indices.length;
    // The wireframe: each edge once, drawn from the same position buffer.
    const edges = uniqueEdges(indices);
    gl.bindVertexArray(l.lineVao);
    gl.bindBuffer(gl.ARRAY_BUFFER, l.buffers.position);
    gl.enableVertexAttribArray(this.lineLoc.position);
    gl.vertexAttribPointer(this.lineLoc.position, 2, gl.FLOAT, false, 0, 0);
    gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, l.buffers.edges);
    gl.bufferData(gl.ELEMENT_ARRAY_BUFFER, edges, gl.STATIC_DRAW);
    l.edgeCount = edges.length;
    gl.bindVertexArray(null);
    this.setHeat(null, uvs.length / 2, i);
  }

  /** Per-vertex heat values in 0..1 (dark blue, red, yellow), or null for none. */
  setHeat(heat, vertexCount, i = 0) {
    if (!heat) return this.setColors(null, vertexCount, i);
    const colors = new Float32Array(heat.length * 3);
    heat.forEach((t, v) => colors.set(ramp(t), 3 * v));
    this.setColors(colors, heat.length, i);
  }

  /** Per-vertex RGB colours (3 floats in 0..1 per vertex) over a layer, or null. */
  setColors(colors, vertexCount, i = 0) {
    const gl = this.gl;
    const l = this.layer(i);
    gl.bindVertexArray(l.vao);
    gl.bindBuffer(gl.ARRAY_BUFFER, l.buffers.tint);
    gl.bufferData(gl.ARRAY_BUFFER, colors ?? new Float32Array(vertexCount * 3), gl.DYNAMIC_DRAW);
    gl.enableVertexAttribArray(this.loc.tint);
    gl.vertexAttribPointer(this.loc.tint, 3, gl.FLOAT, false, 0, 0);
    l.heatOn = Boolean(colors);
  }

  /** Draws layer 0 at `positions` (image pixels) through `view`. */
  draw(positions, view) {
    this.drawLayers([{ index: 0, positions }], view);
  }

  /** Draws `[{ index, positions }]` back to front through `view`. */
  drawLayers(list, view) {
    const gl = this.gl;
    gl.viewport(0, 0, this.canvas.width, this.canvas.height);
    gl.clearColor(0, 0, 0, 0);
    gl.clear(gl.COLOR_BUFFER_BIT);
    gl.useProgram(this.program);
    gl.uniform2f(this.loc.canvas, this.canvas.width, this.canvas.height);
    gl.uniform1f(this.loc.scale, view.scale);
    gl.uniform2f(this.loc.offset, view.offsetX, view.offsetY);
    gl.enable(gl.BLEND);
    gl.blendFunc(gl.ONE, gl.ONE_MINUS_SRC_ALPHA);
    gl.activeTexture(gl.TEXTURE0);
    for (const { index, positions } of list) {
      const l = this.layers[index];
      if (!l?.count || !positions) continue;
      gl.bindVertexArray(l.vao);
      gl.bindBuffer(gl.ARRAY_BUFFER, l.buffers.position);
      gl.bufferData(gl.ARRAY_BUFFER, positions, gl.DYNAMIC_DRAW);
      gl.enableVertexAttribArray(this.loc.position);
      gl.vertexAttribPointer(this.loc.position, 2, gl.FLOAT, false, 0, 0);
      gl.uniform1f(this.loc.heatMix, l.heatOn ? 0.85 : 0);
      gl.bindTexture(gl.TEXTURE_2D, l.texture);
      gl.drawElements(gl.TRIANGLES, l.count, gl.UNSIGNED_INT, 0);
    }
    if (!this.wireframe) return;
    gl.useProgram(this.lineProgram);
    gl.uniform2f(this.lineLoc.canvas, this.canvas.width, this.canvas.height);
    gl.uniform1f(this.lineLoc.scale, view.scale);
    gl.uniform2f(this.lineLoc.offset, view.offsetX, view.offsetY);
    // Premultiplied light blue at 55% (the blend is ONE, ONE_MINUS_SRC_ALPHA).
    gl.uniform4f(this.lineLoc.color, 0.31 * 0.55, 0.765 * 0.55, 0.97 * 0.55, 0.55);
    for (const { index, positions } of list) {
      const l = this.layers[index];
      if (!l?.edgeCount || !positions) continue;
      gl.bindVertexArray(l.lineVao);
      gl.drawElements(gl.LINES, l.edgeCount, gl.UNSIGNED_INT, 0);
    }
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
