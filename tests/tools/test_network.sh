#!/usr/bin/env bash
# `prolit train`, `prolit segment` and `prolit eval-seg` end to end (libtorch build): a model folder
# with its files, segmentation of a frame, a dataset and a folder of Sub{i}_{j} sub-aperture images
# (the same pixels give the same labels), an eval report with the documented keys, and the errors a
# user can run into: an existing --out, an --out inside the dataset, a truncated model, a light
# field with 24 views, a CUDA device on a CPU-only libtorch; eval with a network stage 1 reports
# eval-seg's metrics and checks mIoU against a baseline; and stage 2 on a capture (sub-aperture
# images and a camera file) gives the same estimates as on the frame it was copied from.
set -u
source "$(dirname "$0")/check_lib.sh"
cd "$tmp"
"$prolit" generate --scenario "$src/tests/generator/data/small.json" --frames 3 --seed 5 --out ds >/dev/null 2>&1
check "test dataset generated" test -f ds/manifest.json
"$prolit" train ds --out model --arch lit-xs --epochs 2 --batch 2 --crop 32 --val-fraction 0.34 --threads 1 >log 2>&1
check "train writes the model folder" bash -c "for f in model.pt model.json train.csv train.png train.json checkpoint/state.json; do test -f model/\$f || exit 1; done"
check "train records its sensor augmentation, on by default, in train.json" python3 -c "
import json,sys
a=json.load(open('model/train.json'))['options']['sensor_augment']
sys.exit(0 if a['probability']==0.8 and a['jpeg_quality']==[50,95] and a['shot_noise']==[0,0.003] else 1)"
"$prolit" train ds --out model_plain --arch lit-xs --epochs 2 --batch 2 --crop 32 --val-fraction 0.34 --threads 1 --sensor-augment off >log 2>&1
check "train --sensor-augment off records none and trains other weights" bash -c "python3 -c \"
import json,sys
sys.exit(0 if 'sensor_augment' not in json.load(open('model_plain/train.json'))['options'] else 1)\" && ! cmp -s model/model.pt model_plain/model.pt"
check "train --sensor-augment with another value is refused before writing" bash -c "! '$prolit' train ds --out model_bad --epochs 1 --sensor-augment maybe >log 2>&1 && grep -q 'sensor-augment' log && test ! -e model_bad"
check "the sidecar names arch, front end, rig and the weights' hash" python3 -c "
import json,hashlib,sys
j=json.load(open('model/model.json'))
ok=j['arch']=='lit-xs' and j['front_end']=='lf' and j['rig']=={'rows':5,'cols':5} and j['weights']['sha256']==hashlib.sha256(open('model/model.pt','rb').read()).hexdigest()
sys.exit(0 if ok else 1)"
check "train.csv has a header and one row per epoch" bash -c "[ \$(wc -l <model/train.csv) -eq 3 ] && head -1 model/train.csv | grep -q '^epoch,learning_rate,loss'"
check "train refuses an existing --out" bash -c "! '$prolit' train ds --out model --epochs 1 >log 2>&1 && grep -q 'already exists' log"
check "train refuses an --out inside the dataset" bash -c "! '$prolit' train ds --out ds/m --epochs 1 >log 2>&1 && grep -q 'inside the input dataset' log && test ! -e ds/m"
"$prolit" segment ds/frames/000000 --model model --out seg1 >/dev/null 2>&1
check "segment of a frame writes labels, votes and overlay" bash -c "test -f seg1/segmentation.png && test -f seg1/centre_votes.exr && test -f seg1/overlay.png && test -f seg1/segment.json"
mkdir lytro
for r in 0 1 2 3 4; do for c in 0 1 2 3 4; do cp "ds/frames/000000/view_r${r}_c${c}.png" "lytro/Sub$((r + 1))_$((c + 1)).png"; done; done
"$prolit" segment lytro --model model --out seg2 >/dev/null 2>&1
check "a Sub{i}_{j} folder of the same views gives the same segmentation" cmp seg1/segmentation.png seg2/segmentation.png
"$prolit" segment ds --model model --out seg3 >/dev/null 2>&1
check "segment of a dataset writes one folder per frame" bash -c "test -f seg3/frames/000000/segmentation.png && test -f seg3/frames/000002/segmentation.png && cmp seg1/segmentation.png seg3/frames/000000/segmentation.png"
"$prolit" eval-seg ds --model model --out report.json >log 2>&1
check "eval-seg writes gAcc, mAcc, mIoU, wIoU, BF and the centre error" python3 -c "
import json,sys
j=json.load(open('report.json'))
sys.exit(0 if all(k in j for k in ('gacc','macc','miou','wiou','mean_bf','centre_error_px','classes')) and j['images']==3 else 1)"
check "eval-seg prints a table" grep -q 'mIoU' log
check "eval-seg refuses to write its report into the dataset" bash -c "! '$prolit' eval-seg ds --model model --out ds/report.json >log 2>&1 && grep -q 'inside the input' log && test ! -e ds/report.json"
rm lytro/Sub5_5.png
check "a sub-aperture folder with 24 views is refused" bash -c "! '$prolit' segment lytro --model model --out seg4 >log 2>&1 && grep -q 'do not fill' log && test ! -e seg4"
mkdir bad && cp model/model.json bad/ && head -c 1000 model/model.pt >bad/model.pt
check "a truncated model is refused naming model.pt" bash -c "! '$prolit' segment ds --model bad --out seg5 >log 2>&1 && grep -q 'model.pt' log && grep -q 'SHA-256' log && test ! -e seg5"
mkdir zero && ln -s /dev/zero zero/model.json && cp model/model.pt zero/
check "a model.json that is a link to /dev/zero is refused at once" bash -c "! timeout 20 '$prolit' segment ds --model zero --out seg7 >log 2>&1 && grep -q 'regular file' log && test ! -e seg7"
check "train --out / is refused" bash -c "! '$prolit' train ds --out / --epochs 1 >log 2>&1"
check "train with 1e308 epochs or a negative batch is refused" bash -c "! '$prolit' train ds --out m2 --epochs 1e308 >log 2>&1 && ! '$prolit' train ds --out m2 --batch -1 >log 2>&1 && test ! -e m2"
check "--device cuda on a CPU-only libtorch is a clear error" bash -c "! '$prolit' segment ds --model model --out seg6 --device cuda >log 2>&1 && grep -q 'CUDA' log"
check "segment refuses to write into its input" bash -c "! '$prolit' segment ds --model model --out ds >log 2>&1 && test -f ds/manifest.json"
check "--stage1 MODEL_DIR without a classifier fails naming classifier.json" bash -c "! '$prolit' estimate ds --stage1 model --out est0 >log 2>&1 && grep -q 'classifier.json' log && test ! -e est0"
"$prolit" train-classifier ds --model model --epochs 2 --threads 1 >log 2>&1
check "train-classifier writes classifier.pt and classifier.json into the model folder" bash -c "test -f model/classifier.pt && python3 -c \"import json,sys;j=json.load(open('model/classifier.json'));sys.exit(0 if j['format']=='prolit-mask-classifier' and len(j['classes'])>=1 and j['input']=='mask' else 1)\""
cp -r model model_colour && rm model_colour/classifier.*
"$prolit" train-classifier ds --model model_colour --epochs 1 --threads 1 --input mask+colour >log 2>&1
check "train-classifier --input mask+colour is applied and recorded" python3 -c "import json,sys;sys.exit(0 if json.load(open('model_colour/classifier.json'))['input']=='mask+colour' else 1)"
check "train-classifier --input with another name is refused" bash -c "! '$prolit' train-classifier ds --model model_colour --input depth >log 2>&1 && grep -q 'input' log"
"$prolit" estimate ds --stage1 model --out est1 --particles 40 --iterations 10 >log 2>&1
check "estimate --stage1 MODEL_DIR runs stage 2 on the network's detections" bash -c "python3 -c \"import json,sys;j=json.load(open('est1/estimates.json'));sys.exit(0 if j['stage1']=='model' and len(j['frames'])==3 else 1)\""
# The class head: trained from the model above (--init), it names detections without a classifier.
"$prolit" train ds --out model_head --arch lit-xs --epochs 1 --batch 2 --crop 32 --val-fraction 0.34 --threads 1 --class-head --init model >log 2>&1
check "train --class-head --init records the datasets' classes and the start model" python3 -c "
import json,glob,sys
j=json.load(open('model_head/model.json'))
truth=sorted({(o['class_id'],o['class']) for f in glob.glob('ds/frames/*/frame.json') for o in json.load(open(f))['objects']})
got=sorted((c['class_id'],c['name']) for c in j['object_classes'])
base=json.load(open('model/model.json'))['weights']['sha256']
sys.exit(0 if got==truth and j['training']['init']['weights_sha256']==base and j['training']['class_head'] else 1)"
check "train --init from another architecture is refused before writing" bash -c "! '$prolit' train ds --out m3 --arch lit-s --epochs 1 --init model >log 2>&1 && grep -q 'cannot start' log && test ! -e m3"
"$prolit" segment ds/frames/000000 --model model_head --out seg_head >/dev/null 2>&1
# A grey, non-interlaced PNG's samples (8 or 16 bit), decoded here so that no library's colour
# conversion is in the way.
png_py='import zlib,struct,sys
def png(p):
    d=open(p,"rb").read(); i=8; idat=b""; 
    while i<len(d):
        n,t=struct.unpack(">I4s",d[i:i+8]); c=d[i+8:i+8+n]; i+=12+n
        if t==b"IHDR": w,h,bd,ct,_,_,il=struct.unpack(">IIBBBBB",c)
        elif t==b"IDAT": idat+=c
    assert ct==0 and il==0, "grey, not interlaced"
    bpp=bd//8; raw=zlib.decompress(idat); stride=w*bpp; out=[]; prev=bytearray(stride); k=0
    for y in range(h):
        f=raw[k]; row=bytearray(raw[k+1:k+1+stride]); k+=1+stride
        for x in range(stride):
            a=row[x-bpp] if x>=bpp else 0; b=prev[x]; c=prev[x-bpp] if x>=bpp else 0
            if f==1: row[x]=(row[x]+a)&255
            elif f==2: row[x]=(row[x]+b)&255
            elif f==3: row[x]=(row[x]+(a+b)//2)&255
            elif f==4:
                pa,pb,pc=abs(b-c),abs(a-c),abs(a+b-2*c); row[x]=(row[x]+(a if pa<=pb and pa<=pc else b if pb<=pc else c))&255
        out+= [int.from_bytes(row[j:j+bpp],"big") for j in range(0,stride,bpp)]; prev=row
    return out
'
check "segment with a class head writes classes.png: 0 exactly where the segmentation is background" python3 -c "$png_py
import json
s,c=png('seg_head/segmentation.png'),png('seg_head/classes.png')
k=len(json.load(open('seg_head/segment.json'))['object_classes'])
sys.exit(0 if len(s)==len(c)>0 and all((a==0)==(b==0) and 0<=b<=k for a,b in zip(s,c)) else 1)"
"$prolit" estimate ds --stage1 model_head --out est_head --particles 20 --iterations 3 >log 2>&1
check "estimate with a class head needs no classifier and records what named the objects and the weights" python3 -c "import json,sys;j=json.load(open('est_head/estimates.json'));m=json.load(open('model_head/model.json'))['weights']['sha256'];sys.exit(0 if j['options']['classes']=='head' and len(j['frames'])==3 and j['stage1_weights']=={'model_sha256':m,'classifier_sha256':None} else 1)"
check "--classes classifier on a model without classifier.json fails naming it" bash -c "! '$prolit' estimate ds --stage1 model_head --classes classifier --out est_h1 >log 2>&1 && grep -q 'classifier.json' log && test ! -e est_h1"
check "--classes head on a model without a class head is refused" bash -c "! '$prolit' estimate ds --stage1 model --classes head --out est_h2 >log 2>&1 && grep -q 'no class head' log && test ! -e est_h2"
check "--reject-above with the class head is refused, not ignored" bash -c "! '$prolit' estimate ds --stage1 model_head --reject-above 0.5 --out est_h3 >log 2>&1 && grep -q 'no reject class' log && test ! -e est_h3"
# A capture: the same views as frame 0 under Lytro names, and a camera file with the frame's rig.
# (This 2-epoch model usually detects nothing, and the bundled one detects few objects, so the
# poses' equality rests on the unit test
# CaptureFolderReadsAsTheFramesRigAndViews: same intrinsics, offsets and pixels for every view.)
mkdir cap
for r in 0 1 2 3 4; do for c in 0 1 2 3 4; do cp "ds/frames/000000/view_r${r}_c${c}.png" "cap/Sub$((r + 1))_$((c + 1)).png"; done; done
python3 - <<'PY'
import json
f = json.load(open('ds/frames/000000/frame.json'))
r = f['rig']
K = f['views'][r['centre_view']]['K']  # the centre of an odd grid has no focus shift: K's cx, cy are the rig's
json.dump({'prolit_camera': 1, 'rows': 5, 'cols': 5, 'baseline_m': r['baseline_m'], 'fx': r['fx'], 'fy': r['fy'], 'cx': K[0][2], 'cy': K[1][2],
           'focus_distance_m': r['focus_distance_m']}, open('cam.json', 'w'))
PY
"$prolit" estimate ds/frames/000000 --stage1 model --out estf --particles 40 --iterations 10 >/dev/null 2>&1
"$prolit" estimate cap --camera cam.json --stage1 model --out estc --particles 40 --iterations 10 >log 2>&1
check "a capture with its camera file gives the frame's estimates" python3 -c "
import json,sys
strip=lambda objs: [{k: v for k, v in o.items() if k != 'seconds'} for o in objs]
a=strip(json.load(open('estf/estimates.json'))['frames'][0]['objects']); b=strip(json.load(open('estc/estimates.json'))['frames'][0]['objects'])
sys.exit(0 if a==b else 1)"
check "a capture's estimate writes an overlay" test -f estc/overlays/000000.png
"$prolit" eval --dataset ds --stage1 model --out ev1 --particles 40 --iterations 10 >log 2>&1
check "eval --stage1 MODEL_DIR scores every ground-truth instance" bash -c "python3 -c \"import json,sys;j=json.load(open('ev1/report.json'));sys.exit(0 if j['pose']['all']['instances']>=3 else 1)\""
check "eval --stage1 MODEL_DIR reports the stage-1 metrics that eval-seg computes on the same data" python3 -c "
import json,sys
e=json.load(open('ev1/report.json'))['segmentation']; s=json.load(open('report.json'))
sys.exit(0 if e is not None and all(e[k]==s[k] for k in ('gacc','macc','miou','wiou','mean_bf','classes')) else 1)"
check "eval's report.html has the segmentation table" grep -q 'Stage 1: segmentation' ev1/report.html
check "eval's report names the weights that ran (the SHA-256s of model.json and classifier.json)" python3 -c "
import json,sys
r=json.load(open('ev1/report.json'))['stage1_weights']; m=json.load(open('model/model.json'))['weights']['sha256']
c=json.load(open('model/classifier.json'))['weights']['sha256']
sys.exit(0 if r['model_sha256']==m and r['classifier_sha256']==c else 1)"
check "eval's report gives stage 1's own time per frame" python3 -c "import json,sys;sys.exit(0 if json.load(open('ev1/report.json'))['stage1_seconds_per_frame']>0 else 1)"
python3 -c "
import json
j=json.load(open('ev1/report.json')); j['segmentation']['miou']=1.0; j['pose']['all']['adds_auc']=0.0
json.dump(j, open('better_seg.json','w'))"
"$prolit" eval --dataset ds --stage1 model --out ev2 --particles 40 --iterations 10 --baseline better_seg.json --tolerance 0.1 >log 2>&1
rc=$?
check "a baseline with a better mIoU fails the check naming mIoU (rc $rc)" bash -c "[ $rc -eq 1 ] && grep -q 'mIoU fell' log && ! grep -q 'AUC fell' log"
# The bundled LIT-S (assets/models/lit-s, the default model) on frames of the scenario it was
# trained on that it never saw (seed 77; it was trained on seeds 1-3 of its training-scenario.json, the
# bundled scenario before its appearance block): a
# regression guard below its measured 0.77 mIoU, 0.98 gAcc and 0.85 2-class glass IoU on these frames
# (the model bundled before: 0.75, 0.97, 0.81).
"$prolit" generate --scenario "$src/assets/models/lit-s/training-scenario.json" --frames 3 --seed 77 --out bundled >/dev/null 2>&1
"$prolit" eval-seg bundled --out bundled.json --threads 2 >log 2>&1
check "the bundled model segments unseen bundled-scenario frames (mIoU > 0.6, gAcc > 0.9, glass IoU > 0.65)" python3 -c "
import json,sys
j=json.load(open('bundled.json'))
sys.exit(0 if j['miou']>0.6 and j['gacc']>0.9 and j['two_class']['glass_iou']>0.65 else 1)"
# The classifier's reject threshold is applied: at 0 every mask is dropped, at 1 none is.
for r in 0 1; do "$prolit" eval --dataset bundled --stage1 "$src/assets/models/lit-s" --classes classifier --reject-above $r --fit-classes 1 --out rej$r --particles 20 --iterations 3 >/dev/null 2>&1; done
check "--reject-above is applied (fewer estimates at 0 than at 1; the report records it)" python3 -c "
import json,sys
n=[json.load(open('rej%s/report.json'%r))['detection']['estimates'] for r in ('0','1')]
o=json.load(open('rej1/report.json'))['options']
sys.exit(0 if n[0]<n[1] and o['reject_above']==1 and o['fit_classes']==1 and o['classes']=='classifier' else 1)"
check "--race-iterations or --min-fit-probability with --fit-classes 1 is refused, not ignored" bash -c "! '$prolit' estimate bundled --stage1 '$src/assets/models/lit-s' --fit-classes 1 --race-iterations 5 --out rej_bad >log 2>&1 && grep -q 'fit-classes above 1' log && ! '$prolit' estimate bundled --stage1 '$src/assets/models/lit-s' --fit-classes 1 --min-fit-probability 0 --out rej_bad >log 2>&1 && grep -q 'fit-classes above 1' log && test ! -e rej_bad"
# Byte-identical for any thread count: libtorch's kernels split their sums by thread count, so
# inference runs on one intra-op thread (OneIntraOpThread); before, the votes differed in the last bits.
for t in 1 2; do "$prolit" segment bundled/frames/000000 --threads $t --out segt$t >/dev/null 2>&1; done
check "segment's votes and labels are byte-identical for --threads 1 and 2" bash -c "cmp segt1/centre_votes.exr segt2/centre_votes.exr && cmp segt1/segmentation.png segt2/segmentation.png"
# Test-time augmentation is applied (other votes than one pass), recorded, and as deterministic.
for t in 1 2; do "$prolit" segment bundled/frames/000000 --threads $t --tta flips --out segf$t >/dev/null 2>&1; done
check "segment --tta flips is byte-identical for --threads 1 and 2, differs from one pass and is recorded" bash -c "cmp segf1/centre_votes.exr segf2/centre_votes.exr && cmp segf1/segmentation.png segf2/segmentation.png && ! cmp -s segf1/centre_votes.exr segt1/centre_votes.exr && python3 -c \"import json,sys;sys.exit(0 if json.load(open('segf1/segment.json'))['tta']=='flips' else 1)\""
for v in mean identity; do "$prolit" segment bundled/frames/000000 --tta flips --tta-votes $v --out segv_$v >/dev/null 2>&1; done
check "segment --tta-votes identity keeps the one pass's votes and the flips' labels, and is recorded" bash -c "cmp segv_identity/centre_votes.exr segt1/centre_votes.exr && cmp segv_identity/segmentation.png segf1/segmentation.png && cmp segv_mean/centre_votes.exr segf1/centre_votes.exr && python3 -c \"import json,sys;sys.exit(0 if json.load(open('segv_identity/segment.json'))['tta_votes']=='identity' else 1)\""
check "--tta-votes without --tta is refused, not ignored" bash -c "! '$prolit' segment bundled/frames/000000 --tta-votes identity --out segv3 >log 2>&1 && grep -q 'tta-votes' log && test ! -e segv3"
check "--tta with another name is refused" bash -c "! '$prolit' segment bundled/frames/000000 --tta rotate --out segf3 >log 2>&1 && grep -q 'tta' log && test ! -e segf3"
check "--tta with the oracle is refused, not ignored" bash -c "! '$prolit' estimate bundled --tta flips --out estf_o >log 2>&1 && grep -q 'network stage 1 only' log && test ! -e estf_o"
for t in 1 2; do "$prolit" estimate bundled --stage1 "$src/assets/models/lit-s" --threads $t --out estt$t --particles 30 --iterations 6 >/dev/null 2>&1; done
# estimates.json's frames without their timings, for comparing two runs.
frames_py="import json,sys
def poses(d):
    j=json.load(open(d+'/estimates.json'))
    for f in j['frames']:
        for o in f['objects']: o.pop('seconds',None)
        f.pop('seconds',None)
    return j['frames']
"
check "estimate with the network gives the same poses for --threads 1 and 2" python3 -c "$frames_py
a,b=poses('estt1'),poses('estt2')
sys.exit(0 if a==b and sum(len(f['objects']) for f in a)>0 else 1)"
# --min-fit-probability 1 lets no runner-up in: five classes are then the first class alone.
"$prolit" estimate bundled --stage1 "$src/assets/models/lit-s" --fit-classes 5 --min-fit-probability 1 --out fit5 --particles 30 --iterations 6 >/dev/null 2>&1
"$prolit" estimate bundled --stage1 "$src/assets/models/lit-s" --fit-classes 1 --out fit1 --particles 30 --iterations 6 >/dev/null 2>&1
check "--min-fit-probability is applied (at 1, five classes fit as one) and recorded" python3 -c "$frames_py
a,b=poses('fit5'),poses('fit1');o=json.load(open('fit5/estimates.json'))['options']
sys.exit(0 if a==b and o['min_fit_probability']==1 and o['fit_classes']==5 and sum(len(f['objects']) for f in a)>0 else 1)"
check "the race's defaults resolve by what names the objects (head: 2 classes, runner-up at >= 0.3; classifier: 0.05) and are recorded" python3 -c "
import json,sys
h=json.load(open('estt1/estimates.json'))['options'];c=json.load(open('rej1/report.json'))['options']
sys.exit(0 if h['classes']=='head' and h['fit_classes']==2 and h['min_fit_probability']==0.3 and c['min_fit_probability']==0.05 else 1)"
# A classifier that sees the colour, over the bundled network's detections, in stage 2.
cp -r "$src/assets/models/lit-s" colour_lits && rm colour_lits/classifier.*
"$prolit" train-classifier bundled --model colour_lits --epochs 1 --threads 1 --input mask+colour >/dev/null 2>&1
"$prolit" estimate bundled --stage1 colour_lits --classes classifier --out estcol --particles 20 --iterations 4 >/dev/null 2>&1
check "a mask+colour classifier names the bundled network's detections in stage 2" python3 -c "
import json,sys
j=json.load(open('estcol/estimates.json'));names={'wine_cup','tall_cup','glass_jar','champagne_flute','bottle'}
objs=[o for f in j['frames'] for o in f['objects']]
sys.exit(0 if objs and all(o['class'] in names and o['proposed_class'] in names for o in objs) else 1)"
"$prolit" segment bundled/frames/000001 --out segb >/dev/null 2>&1
check "segment works without --model (the bundled one)" test -f segb/overlay.png
# eval --captures: a capture with ground truth made from bundled frame 0 (its views, its rig as a
# camera file, its object and pose as truth.json, its instance label renumbered as the mask, its
# depth) scores the same instances, with the same errors, as the frame itself.
mkdir -p caps/c0
python3 - <<'PY'
import json, shutil, struct, zlib
f = 'bundled/frames/000000'
j = json.load(open(f + '/frame.json'))
r = j['rig']; c = r['centre_view']; K = j['views'][c]['K']
for v in j['views']:
    shutil.copy(f'{f}/{v["name"]}.png', f'caps/c0/{v["name"]}.png')
json.dump({'prolit_camera': 1, 'baseline_m': r['baseline_m'], 'fx': r['fx'], 'fy': r['fy'], 'cx': K[0][2], 'cy': K[1][2],
           'focus_distance_m': r['focus_distance_m']}, open('caps/c0/camera.json', 'w'))
objs = []
for o in j['objects']:
    p = o['pose_camera_from_object']
    objs.append({'class': o['class'], 'class_id': o['class_id'], 'camera_from_object': [row + [t] for row, t in zip(p['R'], p['t_m'])] + [[0, 0, 0, 1]]})
json.dump({'prolit_capture_truth': 1, 'objects': objs, 'instance_mask': 'mask.png', 'depth': 'depth.exr', 'sequence': j['sample']['sequence']},
          open('caps/c0/truth.json', 'w'))
# The mask: the centre view's 16-bit instance label with each object's id renumbered to its index + 1.
def png16(path):
    d = open(path, 'rb').read(); i = 8; idat = b''
    while i < len(d):
        n, t = struct.unpack('>I4s', d[i:i + 8]); body = d[i + 8:i + 8 + n]; i += 12 + n
        if t == b'IHDR': w, h, bd, ct, _, _, il = struct.unpack('>IIBBBBB', body)
        elif t == b'IDAT': idat += body
    assert bd == 16 and ct == 0 and il == 0
    raw = zlib.decompress(idat); stride = 2 * w; rows = []; prev = bytearray(stride); k = 0
    for y in range(h):
        ft = raw[k]; line = bytearray(raw[k + 1:k + 1 + stride]); k += 1 + stride
        for x in range(stride):
            a = line[x - 2] if x >= 2 else 0; b = prev[x]; cc = prev[x - 2] if x >= 2 else 0
            if ft == 1: line[x] = (line[x] + a) & 255
            elif ft == 2: line[x] = (line[x] + b) & 255
            elif ft == 3: line[x] = (line[x] + (a + b) // 2) & 255
            elif ft == 4:
                pa, pb, pc = abs(b - cc), abs(a - cc), abs(a + b - 2 * cc)
                line[x] = (line[x] + (a if pa <= pb and pa <= pc else b if pb <= pc else cc)) & 255
        rows.append([line[2 * x] << 8 | line[2 * x + 1] for x in range(w)]); prev = line
    return w, h, rows
name = j['views'][c]['name']
w, h, rows = png16(f'{f}/labels/{name}_instance.png')
ids = {o['instance_id']: k + 1 for k, o in enumerate(j['objects'])}
raw = b''.join(b'\0' + b''.join(struct.pack('>H', ids.get(v, 0)) for v in row) for row in rows)
chunk = lambda t, b: struct.pack('>I', len(b)) + t + b + struct.pack('>I', zlib.crc32(t + b) & 0xffffffff)
open('caps/c0/mask.png', 'wb').write(b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', struct.pack('>IIBBBBB', w, h, 16, 0, 0, 0, 0)) + chunk(b'IDAT', zlib.compress(raw)) + chunk(b'IEND', b''))
shutil.copy(f'{f}/labels/{name}_depth.exr', 'caps/c0/depth.exr')
PY
bundled_model="$src/assets/models/lit-s"
"$prolit" eval --dataset bundled --stage1 "$bundled_model" --out ev_frames --particles 20 --iterations 3 >/dev/null 2>&1
"$prolit" eval --captures caps --stage1 "$bundled_model" --out ev_caps --particles 20 --iterations 3 >log 2>&1
check "eval --captures scores a capture made from a frame as the frame (same instances, same ADD-S, VSD, MSSD)" python3 -c "
import json, sys
a = [i for i in json.load(open('ev_frames/report.json'))['instances'] if i['frame'] == 0]
b = json.load(open('ev_caps/report.json'))['instances']
key = lambda i: (i['class'], i['adds_m'], i['mssd_m'], i['vsd'])
sys.exit(0 if a and sorted(map(key, a)) == sorted(map(key, b)) and json.load(open('ev_caps/report.json'))['input']['captures'] == 'caps' else 1)"
check "eval --captures with the oracle is refused (a capture has no labels)" bash -c "! '$prolit' eval --captures caps --out ev_o >log 2>&1 && grep -q 'no labels for the oracle' log && test ! -e ev_o"
cp -r caps caps_bad && python3 -c "
import json; p = 'caps_bad/c0/truth.json'; j = json.load(open(p)); j['objects'][0]['class'] = 'teapot'; json.dump(j, open(p, 'w'))"
check "a truth file naming a class without a model is refused before anything is written" bash -c "! '$prolit' eval --captures caps_bad --stage1 '$bundled_model' --out ev_b >log 2>&1 && grep -q \"class 'teapot'\" log && test ! -e ev_b"
rm -rf caps_bad && cp -r caps caps_bad && mkdir caps_bad/c1
check "a sub-folder that is not a capture is refused naming it" bash -c "! '$prolit' eval --captures caps_bad --stage1 '$bundled_model' --out ev_b >log 2>&1 && grep -q 'c1: is not a capture' log"

# Reliability round 3: nothing prolit did not write is replaced or deleted, numbers are checked
# before anything is created, a model's sidecar is read strictly and bound to its weights.
mkdir other && echo mine >other/my_weights.pt
cp -r model model_link && rm -rf model_link/checkpoint && ln -s "$PWD/other" model_link/checkpoint
check "train --resume through a checkpoint link is refused" bash -c "! '$prolit' train ds --out model_link --resume --arch lit-xs --epochs 3 --batch 2 --crop 32 --val-fraction 0.34 --threads 1 >log 2>&1 && grep -q 'checkpoint: is a link' log"
check "...and the link's target is untouched" bash -c "test \"\$(ls other)\" = my_weights.pt && grep -qx mine other/my_weights.pt"
mkdir decoy && echo canary >decoy/canary.txt && echo '{"not": "prolit"}' >decoy/segment.json
check "segment --overwrite of a folder holding segment.json {\"not\": \"prolit\"} is refused" bash -c "! '$prolit' segment ds/frames/000000 --model model --out decoy --overwrite >log 2>&1 && grep -q 'is not output of .prolit segment.' log && grep -qx canary decoy/canary.txt"
"$prolit" generate --scenario "$src/tests/generator/data/tiny.json" --frames 1 --seed 2 --out ds_other >/dev/null 2>&1
cp ds_other/dataset.json dataset_before.json
check "eval-seg --out another dataset's dataset.json --overwrite is refused" bash -c "! '$prolit' eval-seg ds --model model --out ds_other/dataset.json --overwrite >log 2>&1 && grep -q 'prolit-segmentation-report' log && cmp ds_other/dataset.json dataset_before.json"
check "eval-seg --out in a missing folder is refused before evaluating" bash -c "! '$prolit' eval-seg ds --model model --out missing/r.json >log 2>&1 && grep -q 'does not exist' log && ! grep -q partial log"
check "eval-seg --overwrite replaces its own report" bash -c "'$prolit' eval-seg ds --model model --out report.json --overwrite >log 2>&1"
cp model/classifier.json classifier_before.json
check "train-classifier refuses to replace a classifier without --overwrite" bash -c "! '$prolit' train-classifier ds --model model --epochs 1 --threads 1 >log 2>&1 && grep -q 'use --overwrite' log && cmp model/classifier.json classifier_before.json"
check "train-classifier --overwrite replaces it" bash -c "'$prolit' train-classifier ds --model model --epochs 1 --threads 1 --overwrite >log 2>&1 && ! cmp -s model/classifier.json classifier_before.json"
bundled_sum=$(cat "$src"/assets/models/lit-s/* | sha256sum)
check "train-classifier never writes into the bundled model" bash -c "! '$prolit' train-classifier ds --model '$src/assets/models/lit-s' --epochs 1 --overwrite >log 2>&1 && grep -q 'bundled data' log && test \"\$(cat '$src'/assets/models/lit-s/* | sha256sum)\" = '$bundled_sum'"
check "train with a dataset named twice is refused" bash -c "! '$prolit' train ds ./ds/ --out m_dup --epochs 1 >log 2>&1 && grep -q 'same dataset' log && test ! -e m_dup"
check "train --final-lr nan and --lr 1e300 are refused before anything is created" bash -c "! '$prolit' train ds --out m_nan --final-lr nan >log 2>&1 && grep -q 'not a finite number' log && ! '$prolit' train ds --out m_nan --lr 1e300 >log 2>&1 && grep -q -- '--lr' log && test ! -e m_nan"
check "train --seed -1 is refused" bash -c "! '$prolit' train ds --out m_seed --seed -1 >log 2>&1 && grep -q 'must not be negative' log && test ! -e m_seed"
# edited_model <python edit of j> <rebind 0|1> <text>: a copy of model/ whose sidecar was edited
# (with rebind 1 its sidecar_sha256 recomputed as prolit does: SHA-256 of the compact, key-sorted
# JSON without that key, so the field checks themselves are reached); segment must refuse it.
edited_model() {
  rm -rf m_edit && cp -r model m_edit
  python3 - "$1" "$2" <<'PY'
import hashlib, json, sys
j = json.load(open('m_edit/model.json'))
exec(sys.argv[1])
if sys.argv[2] == '1':
    j.pop('sidecar_sha256', None)
    j['sidecar_sha256'] = hashlib.sha256(json.dumps(j, separators=(',', ':'), sort_keys=True, ensure_ascii=False).encode()).hexdigest()
json.dump(j, open('m_edit/model.json', 'w'))
PY
  ! "$prolit" segment ds/frames/000000 --model m_edit --out seg_edit >log 2>&1 && grep -q "m_edit/model.json" log && grep -q -- "$3" log && test ! -e seg_edit
}
check "the test's digest is prolit's: a rebound, unedited sidecar loads" bash -c "rm -rf m_same && cp -r model m_same && python3 -c \"
import hashlib, json
j = json.load(open('m_same/model.json')); d = j.pop('sidecar_sha256')
assert d == hashlib.sha256(json.dumps(j, separators=(',', ':'), sort_keys=True, ensure_ascii=False).encode()).hexdigest()\" && '$prolit' segment ds/frames/000000 --model m_same --out seg_same >/dev/null 2>&1"
check "a sidecar whose rig rows are 4294967301 is refused" edited_model "j['rig']['rows'] = 4294967301" 1 "rig/rows"
check "a sidecar whose rig rows are 5.9 is refused" edited_model "j['rig']['rows'] = 5.9" 1 "rig/rows"
check "a sidecar with format_version 1.7 is refused" edited_model "j['format_version'] = 1.7" 1 "format_version"
check "a sidecar with a width of 2^32 + 224 is refused" edited_model "j['input']['width'] = 2**32 + 224" 1 "input/width"
check "a sidecar with class_id 0 is refused" edited_model "j['object_classes'] = [{'name': 'x', 'class_id': 0}]" 1 "class_id"
check "a format 1 sidecar (no digest) is refused, saying why" edited_model "j['format_version'] = 1; j.pop('sidecar_sha256')" 0 "no digest"
check "an edited class_id is refused: the digest binds it" edited_model "j.setdefault('object_classes', [{'name': 'x', 'class_id': 1}]); j['object_classes'][0]['class_id'] = 99" 0 "sidecar_sha256 does not match"
check "swapped class names are refused: the digest binds them" edited_model "j['classes'] = list(reversed(j['classes']))" 0 "sidecar_sha256 does not match"
[ "$fails" -eq 0 ] && echo "all network checks passed" || echo "$fails network checks failed"
exit "$fails"
