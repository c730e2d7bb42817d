/**
 * The three.js scene everything is drawn in: renderer, camera with orbit controls, lights,
 * a ground grid that receives shadows. Sizes follow the character's (a BVH may be in cm,
 * m or inches), set through setScale.
 *
 *   const stage = new Stage(container);
 *   stage.scene.add(view.object);
 *   stage.setScale(CHARACTER_CM);              // character height in clip units
 *   stage.frame(center, radius);               // look at a region
 *   stage.render();
 *   stage.dispose();
 */
import {
	Color,
	DirectionalLight,
	HemisphereLight,
	Mesh,
	PCFShadowMap,
	PerspectiveCamera,
	PlaneGeometry,
	Scene,
	ShadowMaterial,
	Vector3,
	WebGLRenderer,
} from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { GroundGrid } from './ground_grid';

/** The dataset character's height (cm): the scale of the stage until a clip says otherwise, of the explorer's views and the IK gizmos. */
export const CHARACTER_CM = 170;
const BACKGROUND = 0x1b1f27;
const GRID_CENTER = 0x66728a;
const GRID_LINES = 0x3b4352;
const VIEW_DIRECTION = new Vector3(0.55, 0.35, 1).normalize(); // front-right, a little above
const SOFTWARE_RENDERERS = /swiftshader|llvmpipe|softpipe|software/i;

/** Whether a WebGL context runs on a software rasteriser (SwiftShader, Mesa's llvmpipe), by its renderer string. */
export function software_webgl(gl: WebGLRenderingContext | WebGL2RenderingContext): boolean {
	const info = gl.getExtension('WEBGL_debug_renderer_info');
	return SOFTWARE_RENDERERS.test(String(gl.getParameter(info === null ? gl.RENDERER : info.UNMASKED_RENDERER_WEBGL)));
}

/**
 * Whether this browser's WebGL 2 runs on a software rasteriser, asked of a throwaway context:
 * multisampling is fixed when a context is made, so three.js's renderer is then made once,
 * with or without it (making one and then another cost the first frame a whole renderer's
 * set-up, dozens of synchronous calls to the GPU process).
 */
function software_rasteriser(): boolean {
	const gl = document.createElement('canvas').getContext('webgl2');
	if (gl === null) return false; // three.js's renderer reports the missing WebGL 2
	const software = software_webgl(gl);
	gl.getExtension('WEBGL_lose_context')?.loseContext();
	return software;
}
const _offset = new Vector3();

export class Stage {
	readonly renderer: WebGLRenderer;
	readonly scene = new Scene();
	readonly camera: PerspectiveCamera;
	readonly controls: OrbitControls;
	private readonly sun = new DirectionalLight(0xffffff, 2.2);
	private readonly ground: Mesh<PlaneGeometry, ShadowMaterial>;
	private grid: GroundGrid | null = null;
	private scale = 0;
	private readonly resizeObserver: ResizeObserver;
	/** Set by anything that changes the picture without the caller knowing (orbiting, resizing). */
	needsRender = true;
	/**
	 * Told the start and end (performance.now()) of every render(): set by the latency
	 * benchmark's hook (ui/hooks/latency_hook.ts) while it measures, null otherwise.
	 */
	onRender: ((start: number, end: number) => void) | null = null;

	/** WebGL runs on a software rasteriser here (no GPU): drawn without multisampling or shadows, at one pixel per CSS pixel. */
	readonly softwareRendering: boolean;

	constructor(private readonly container: HTMLElement) {
		// On a software rasteriser every frame is CPU work beside the decoder worker and the IK
		// solver; 4× multisampling quadruples its fragment work, so there (only) the renderer is
		// made without it. There the shadow is left out too: it draws the scene a second time
		// into a 1024² map every frame, and its shader variants are most of what the first frame
		// waits for to compile.
		this.softwareRendering = software_rasteriser();
		this.renderer = new WebGLRenderer({ antialias: !this.softwareRendering });
		this.renderer.setPixelRatio(this.softwareRendering ? 1 : Math.min(window.devicePixelRatio, 2));
		this.renderer.shadowMap.enabled = !this.softwareRendering;
		this.renderer.shadowMap.type = PCFShadowMap;
		this.renderer.domElement.setAttribute(
			'aria-label',
			'skeleton viewport: drag to orbit, scroll to zoom, right-drag to pan',
		);
		container.appendChild(this.renderer.domElement);

		this.scene.background = new Color(BACKGROUND);
		this.camera = new PerspectiveCamera(40, 1, 1, 1000);
		this.controls = new OrbitControls(this.camera, this.renderer.domElement);
		this.controls.enableDamping = false; // damping keeps moving after input; follow mode would fight it
		this.controls.addEventListener('change', this.onChange);

		this.scene.add(new HemisphereLight(0xdde6ff, 0x2a2218, 1.4));
		this.sun.castShadow = !this.softwareRendering;
		this.sun.shadow.mapSize.set(1024, 1024);
		this.scene.add(this.sun, this.sun.target);
		this.ground = new Mesh(new PlaneGeometry(1, 1), new ShadowMaterial({ opacity: 0.35 }));
		this.ground.rotation.x = -Math.PI / 2;
		this.ground.receiveShadow = true;
		this.ground.visible = !this.softwareRendering; // a ShadowMaterial draws nothing but the shadow
		this.scene.add(this.ground);

		this.resizeObserver = new ResizeObserver(() => this.resize());
		this.resizeObserver.observe(container);
		this.resize();
		this.setScale(CHARACTER_CM);
	}

	/** Grid spacing, clipping planes and shadow frustum for a character `size` units tall. */
	setScale(size: number): void {
		if (size === this.scale || !(size > 0)) return;
		this.scale = size;
		const cell = 10 ** Math.floor(Math.log10(size)); // 100 cm, 1 m, 10 in
		const extent = 40 * cell;
		if (this.grid !== null) {
			this.scene.remove(this.grid);
			this.grid.dispose();
		}
		this.grid = new GroundGrid(40, cell, GRID_CENTER, GRID_LINES);
		this.grid.position.y = 0.001 * size; // over the shadow plane (which writes depth), under the root path
		this.scene.add(this.grid);
		this.ground.scale.set(extent, extent, 1);
		this.camera.near = size * 0.01;
		this.camera.far = size * 200;
		this.camera.updateProjectionMatrix();
		const shadow = this.sun.shadow.camera;
		shadow.left = shadow.bottom = -1.5 * size;
		shadow.right = shadow.top = 1.5 * size;
		shadow.near = 0.1 * size;
		shadow.far = 8 * size;
		shadow.updateProjectionMatrix();
		this.controls.minDistance = size * 0.2;
		this.controls.maxDistance = size * 60;
	}

	/** Points the camera at `center` from the default direction, far enough to see `radius` around it. */
	frame(center: Vector3, radius: number): void {
		const fov = (this.camera.fov * Math.PI) / 180;
		const fit = Math.min(fov, fov * this.camera.aspect) / 2;
		const distance = (radius / Math.sin(fit)) * 1.05;
		this.controls.target.copy(center);
		this.camera.position.copy(center).addScaledVector(VIEW_DIRECTION, distance);
		this.controls.update();
		this.aimSun();
	}

	/** Moves the camera and its target together, keeping the user's orbit angle and zoom. */
	pan(delta: Vector3): void {
		this.camera.position.add(delta);
		this.controls.target.add(delta);
		this.controls.update();
		this.aimSun();
	}

	render(): void {
		const start = this.onRender === null ? 0 : performance.now();
		this.renderer.render(this.scene, this.camera);
		this.needsRender = false;
		this.onRender?.(start, performance.now());
	}

	dispose(): void {
		this.resizeObserver.disconnect();
		this.controls.removeEventListener('change', this.onChange);
		this.controls.dispose();
		this.grid?.dispose();
		this.ground.geometry.dispose();
		this.ground.material.dispose();
		this.sun.dispose();
		this.renderer.dispose();
		this.renderer.domElement.remove();
	}

	/** The shadow frustum covers only a few character sizes, so it travels with the target. */
	private aimSun(): void {
		const target = this.controls.target;
		this.sun.target.position.set(target.x, 0, target.z);
		_offset.set(0.6, 2.5, 1.2).multiplyScalar(this.scale * 1.5);
		this.sun.position.copy(this.sun.target.position).add(_offset);
	}

	private readonly onChange = (): void => {
		this.needsRender = true;
	};

	private resize(): void {
		const width = Math.max(1, this.container.clientWidth),
			height = Math.max(1, this.container.clientHeight);
		this.renderer.setSize(width, height);
		this.camera.aspect = width / height;
		this.camera.updateProjectionMatrix();
		this.needsRender = true;
	}
}
