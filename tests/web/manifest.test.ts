import { createHash } from 'node:crypto';
import { afterEach, describe, expect, it, vi } from 'vitest';
import { FieldError } from '../../web/src/fields';
import { fetch_verified } from '../../web/src/io/fetch_verified';
import { load_dataset_skeleton, read_manifest } from '../../web/src/model/manifest';
import { readJson, readText } from './fixtures';

const URL_OF = new URL('http://motion-lab.test/models/manifest.json');
const manifest = readJson('public/models/manifest.json') as Record<string, unknown>;

function readEdited(edit: (doc: Record<string, unknown>) => void): unknown {
	const copy = structuredClone(manifest);
	edit(copy);
	try {
		read_manifest(copy, URL_OF);
	} catch (error) {
		return error;
	}
	return null;
}

/** fetch() answering from a table of URL → body, 404 otherwise. */
function serve(files: Record<string, string>): void {
	vi.stubGlobal('fetch', async (url: URL | string) => {
		const body = files[String(url)];
		return body === undefined ? new Response('missing', { status: 404 }) : new Response(body);
	});
}

afterEach(() => {
	vi.unstubAllGlobals();
});

describe('the manifest', () => {
	it('reads the committed manifest, resolving files against its own URL', () => {
		const read = read_manifest(manifest, URL_OF);
		expect(read.skeleton.url.href).toBe('http://motion-lab.test/skeleton.json');
		expect(read.fps).toBe(30);
		expect(read.attribution.license).toBe('CC BY-NC 4.0');
		expect(read.attribution.dataset).toBe('Bandai-Namco-Research-Motiondataset-2');
		expect(read.models).toHaveLength((manifest.models as unknown[]).length);
		expect(read.ikPriors).toHaveLength((manifest.ik_priors as unknown[]).length);
	});

	it("lists the other people's sources a model trained on exactly when a model's recipe names them", () => {
		const read = read_manifest(manifest, URL_OF);
		const people = (manifest.models as { recipe: { unlabelled_fraction?: number } }[]).some(
			(m) => (m.recipe.unlabelled_fraction ?? 0) > 0,
		);
		expect(read.attribution.alsoTrainedOn.length > 0).toBe(people);
		for (const source of read.attribution.alsoTrainedOn) {
			expect(source.license).not.toBe('');
			expect(source.url).toMatch(/^https:\/\//);
		}
		const error = readEdited((d) => {
			(d.attribution as Record<string, unknown>).also_trained_on = [{ dataset: 'x', url: 'https://x' }];
		});
		expect((error as Error).message).toBe(
			'/models/manifest.json: field "attribution.also_trained_on[0].license" is missing',
		);
	});

	it('names the file and the field when the version is wrong', () => {
		const error = readEdited((d) => {
			d.version = 2;
		});
		expect(error).toBeInstanceOf(FieldError);
		expect((error as Error).message).toBe('/models/manifest.json: field "version" must be 1, found 2');
	});

	it.each([
		[
			'format',
			(d: Record<string, unknown>) => {
				delete d.format;
			},
			'field "format" is missing',
		],
		[
			'skeleton.sha256',
			(d: Record<string, unknown>) => {
				delete (d.skeleton as Record<string, unknown>).sha256;
			},
			'field "skeleton.sha256" is missing',
		],
		[
			'attribution.license',
			(d: Record<string, unknown>) => {
				(d.attribution as Record<string, unknown>).license = 7;
			},
			'field "attribution.license" must be a string, found 7',
		],
		[
			'pose_representation',
			(d: Record<string, unknown>) => {
				d.pose_representation = 'euler-v0';
			},
			'field "pose_representation" must be "bn2-expmap-meanref-v1", found "euler-v0"',
		],
		[
			'models',
			(d: Record<string, unknown>) => {
				d.models = {};
			},
			'field "models" must be an array, found {}',
		],
		[
			'ik_priors[1]',
			(d: Record<string, unknown>) => {
				d.ik_priors = [{ name: 'a' }, 'b'];
			},
			'field "ik_priors[1]" must be an object, found "b"',
		],
	])('names a bad %s', (_, edit, message) => {
		const error = readEdited(edit);
		expect(error).toBeInstanceOf(FieldError);
		expect((error as Error).message).toBe(`/models/manifest.json: ${message}`);
	});

	it('keeps model entries so their own fields fail by name later', () => {
		const copy = structuredClone(manifest);
		copy.models = [{ name: 'casae' }];
		const [entry] = read_manifest(copy, URL_OF).models;
		expect(entry.string('name')).toBe('casae');
		expect(() => entry.string('decoder')).toThrow('/models/manifest.json: field "models[0].decoder" is missing');
	});
});

describe('files the manifest names', () => {
	const skeletonText = readText('public/skeleton.json');
	const sha256 = createHash('sha256').update(skeletonText).digest('hex');

	it("the committed skeleton.json matches the manifest's sha256", () => {
		expect((manifest.skeleton as { sha256: string }).sha256).toBe(sha256);
	});

	it('loads the dataset skeleton after checking its sha256', async () => {
		serve({ 'http://motion-lab.test/skeleton.json': skeletonText });
		const dataset = await load_dataset_skeleton(read_manifest(manifest, URL_OF));
		expect(dataset.spec.dim).toBe(67);
	});

	it('refuses a stale or corrupt copy by name', async () => {
		serve({ 'http://motion-lab.test/skeleton.json': `${skeletonText} ` });
		const ref = read_manifest(manifest, URL_OF).skeleton;
		await expect(fetch_verified(ref)).rejects.toThrow(
			/^\/skeleton\.json: sha256 [0-9a-f]{12}… does not match the manifest's/,
		);
	});

	it('names a missing file', async () => {
		serve({});
		await expect(fetch_verified(read_manifest(manifest, URL_OF).skeleton)).rejects.toThrow('/skeleton.json: HTTP 404');
	});
});
