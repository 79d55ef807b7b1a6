#!/usr/bin/env bash
# `prolit estimate` and `prolit eval` end to end on a small dataset: outputs exist and parse, the
# same command with 1 and 2 threads gives the same numbers, --baseline passes on the same
# configuration and fails (exit 1, naming the metric) on a deliberately worse one, and options
# that are not available are refused, not ignored.
set -u
source "$(dirname "$0")/check_lib.sh"
cd "$tmp"
"$prolit" generate --scenario "$src/tests/generator/data/small.json" --frames 3 --seed 5 --out ds >/dev/null 2>&1
check "test dataset generated" test -f ds/manifest.json
fast=(--particles 60 --iterations 25)
"$prolit" estimate ds --out est "${fast[@]}" >/dev/null 2>&1
check "estimate writes estimates.json and a BOP results CSV" bash -c "test -f est/estimates.json && head -1 est/bop_results.csv | grep -q '^scene_id,im_id,obj_id,score,R,t,time$'"
check "one CSV row per estimated object" bash -c "[ \$(python3 -c \"import json;print(sum(len(f['objects']) for f in json.load(open('est/estimates.json'))['frames']))\") -eq \$((\$(wc -l <est/bop_results.csv) - 1)) ]"
check "estimate writes one overlay per frame, the centre view's size" python3 - <<'PY'
import json, struct, glob, sys
def size(p):
    d = open(p, 'rb').read(24)
    assert d[:8] == b'\x89PNG\r\n\x1a\n', p
    return struct.unpack('>II', d[16:24])
rig = json.load(open('ds/frames/000000/frame.json'))['rig']
files = sorted(glob.glob('est/overlays/*.png'))
sys.exit(0 if len(files) == 3 and all(size(f) == (rig['width'], rig['height']) for f in files) else 1)
PY
check "the overlay differs from the centre view (outlines drawn)" bash -c "! cmp -s est/overlays/000000.png ds/frames/000000/view_r2_c2.png"
"$prolit" eval --dataset ds --out r1 --threads 1 "${fast[@]}" >/dev/null 2>&1
check "eval writes report.html with the plot and the worst cases it names" bash -c "test -f r1/report.html && test -f r1/accuracy_threshold.png && python3 - <<'PY'
import json, re, os, sys
html = open('r1/report.html').read()
rep = json.load(open('r1/report.json'))
imgs = re.findall(r'<img src=\"([^\"]+)\"', html)
ok = 'accuracy_threshold.png' in imgs and any(i.startswith('worst/') for i in imgs) and all(os.path.isfile('r1/' + i) for i in imgs)
ok = ok and '%.3f' % rep['pose']['all']['adds_auc'] in html and 'Table II' in html and '0.45' in html
d = rep['detection']
ok = ok and d['matched'] == sum(1 for i in rep['instances'] if i['adds_m'] is not None) and abs(d['recall'] - d['matched'] / len(rep['instances'])) < 1e-12
sys.exit(0 if ok else 1)
PY"
"$prolit" eval --dataset ds --out r2 --threads 2 "${fast[@]}" --baseline r1/report.json --tolerance 0 >log 2>&1
rc=$?
check "same configuration against its own baseline exits 0 (rc $rc)" [ "$rc" -eq 0 ]
check "1 and 2 threads give the same pose numbers" bash -c "python3 -c \"import json,sys;a=json.load(open('r1/report.json'));b=json.load(open('r2/report.json'));sys.exit(0 if a['pose']['all']['adds_auc']==b['pose']['all']['adds_auc'] and [i['adds_m'] for i in a['instances']]==[i['adds_m'] for i in b['instances']] else 1)\""
check "a run against its own baseline: paired change 0 (a 0-width interval, or none for one sequence), over the dataset's sequences" python3 - <<'PY'
import json, glob, sys
r = json.load(open('r2/report.json'))
p = r['baseline']['paired']
seqs = {json.load(open(f))['sample']['sequence'] for f in glob.glob('ds/frames/*/frame.json')}
a = r['pose']['all']
# One sequence has no spread to resample: no interval (null, with the reason), never a 0-width one.
if len(seqs) == 1:
    ok = p['ci95'] is None and 'cluster' in p['ci95_why_not'] and a['adds_auc_ci95'] is None
else:
    ok = p['ci95'] == [0, 0] and a['adds_auc_ci95'][0] <= a['adds_auc'] <= a['adds_auc_ci95'][1]
ok = ok and p['adds_auc_difference'] == 0 and p['instances'] == len(r['instances']) and p['clusters'] == len(seqs)
ok = ok and r['pose']['uncertainty']['clusters'] == len(seqs)
ok = ok and all(i['sequence'] in seqs and len(i['truth_t_m']) == 3 for i in r['instances'])
sys.exit(0 if ok else 1)
PY
check "the baseline has a meaningful AUC (> 0.3)" python3 -c "import json,sys;sys.exit(0 if json.load(open('r1/report.json'))['pose']['all']['adds_auc'] > 0.3 else 1)"
"$prolit" eval --dataset ds --out r3 --particles 2 --iterations 1 --baseline r1/report.json --tolerance 0.01 >log 2>&1
rc=$?
check "a deliberately worse configuration fails the baseline check naming the metric (rc $rc)" bash -c "[ $rc -eq 1 ] && grep -q 'pooled ADD-S AUC fell' log"
check "its report gives the paired change, the difference of the two AUCs, inside its interval" python3 -c "
import json,sys
a=json.load(open('r1/report.json'));b=json.load(open('r3/report.json'));p=b['baseline']['paired']
d=b['pose']['all']['adds_auc']-a['pose']['all']['adds_auc']
inside = p['ci95'][0] <= d <= p['ci95'][1] if p['ci95'] is not None else 'cluster' in p['ci95_why_not']  # one sequence: no interval
sys.exit(0 if d < 0 and abs(p['adds_auc_difference']-d) < 1e-12 and inside else 1)"
check "--stage1 with something that is no model folder is refused, not ignored" bash -c "! '$prolit' estimate ds --out e2 --stage1 somewhere >log 2>&1 && grep -Eq \"only 'oracle'|expected 'oracle' or a model folder\" log && test ! -e e2"
check "--method pmcl with a network stage 1 is refused, not ignored" bash -c "! '$prolit' eval --dataset ds --out e3 --method pmcl --stage1 somewhere >log 2>&1 && grep -q \"stage1 oracle\" log && test ! -e e3"
"$prolit" eval --dataset ds --out pm --method pmcl "${fast[@]}" >log 2>&1
check "eval --method pmcl scores the same instances as lit" python3 -c "import json,sys;a=json.load(open('r1/report.json'));b=json.load(open('pm/report.json'));sys.exit(0 if b['method']=='pmcl' and b['pmcl']['search_size_m']==0.4 and [i['instance_id'] for i in a['instances']]==[i['instance_id'] for i in b['instances']] and b['detection']['matched']==len(b['instances']) and all(i['adds_m'] is not None and 0 <= i['score'] <= 1 for i in b['instances']) else 1)"
check "PMCL is a different method: its errors are not LIT's" python3 -c "import json,sys;a=json.load(open('r1/report.json'));b=json.load(open('pm/report.json'));sys.exit(0 if [i['adds_m'] for i in a['instances']]!=[i['adds_m'] for i in b['instances']] else 1)"
check "a PMCL depth step larger than half the search cube is refused" bash -c "! '$prolit' eval --dataset ds --out e9 --method pmcl --pmcl-search-size 0.05 --pmcl-depth-step 0.04 >log 2>&1 && grep -q 'depth step' log && test ! -e e9"
check "--seed or --frames with --dataset is refused, not ignored" bash -c "! '$prolit' eval --dataset ds --out e10 --seed 3 >log 2>&1 && grep -q 'applies to --scenario only' log && ! '$prolit' eval --dataset ds --out e10 --frames 2 >log 2>&1 && grep -q 'applies to --scenario only' log && test ! -e e10"
check "the oracle's detections are the labelled boxes: VOC detection mAP 1 over the classes present" python3 -c "
import json,sys
a=json.load(open('r1/report.json'))['detection']['voc_ap']
sys.exit(0 if a['map']==1.0 and a['iou_threshold']==0.5 and all(c['ap']==1.0 and c['positives']>0 for c in a['per_class'].values()) else 1)"
check "the oracle segments every instance as one object of its own class: a diagonal confusion matrix" python3 -c "
import json,sys
r=json.load(open('r1/report.json'));c=r['detection']['classes'];n=len(r['instances'])
diag=all(k==t for t,row in c['confusion'].items() for k in row)
sys.exit(0 if n>0 and c['instances']==n and c['segmented']==n and c['final_accuracy']==1.0 and c['proposed_accuracy']==1.0 and diag and sum(sum(row.values()) for row in c['confusion'].values())==n else 1)"
check "an oracle report has no segmentation block to compare (null)" python3 -c "import json,sys;sys.exit(0 if json.load(open('r1/report.json'))['segmentation'] is None else 1)"
check "--fit-classes, --reject-above and --classes with the oracle are refused, not ignored" bash -c "! '$prolit' eval --dataset ds --out e11 --fit-classes 3 >log 2>&1 && grep -q 'network stage 1 only' log && ! '$prolit' estimate ds --out e11 --reject-above 0.2 >log 2>&1 && grep -q 'network stage 1 only' log && ! '$prolit' eval --dataset ds --out e11 --fit-classes 2 --race-iterations 5 >log 2>&1 && grep -q 'network stage 1 only' log && ! '$prolit' eval --dataset ds --out e11 --min-fit-probability 0 >log 2>&1 && grep -q 'network stage 1 only' log && ! '$prolit' estimate ds --out e11 --classes head >log 2>&1 && grep -q 'network stage 1 only' log && test ! -e e11"
check "a PMCL-only option without --method pmcl is refused" bash -c "! '$prolit' eval --dataset ds --out e5 --pmcl-depth-step 0.01 >log 2>&1 && grep -q 'applies to --method pmcl only' log && test ! -e e5"
check "estimate on a folder that is neither a frame nor a dataset fails naming it" bash -c "mkdir empty && ! '$prolit' estimate empty --out e4 >log 2>&1 && grep -q 'neither a prolit frame' log"
mkdir cap
for r in 0 1 2 3 4; do for c in 0 1 2 3 4; do cp "ds/frames/000000/view_r${r}_c${c}.png" "cap/Sub$((r + 1))_$((c + 1)).png"; done; done
echo '{"prolit_camera": 1, "baseline_m": 0.001, "hfov_deg": 40}' >cam.json
check "a capture with the oracle is refused (no labels), naming --stage1" bash -c "! '$prolit' estimate cap --camera cam.json --out e6 >log 2>&1 && grep -q 'no labels for the oracle' log && test ! -e e6"
check "--camera with a prolit frame is refused, not ignored" bash -c "! '$prolit' estimate ds/frames/000000 --camera cam.json --out e7 >log 2>&1 && grep -q 'captures only' log && test ! -e e7"
echo '{"prolit_camera": 1, "baseline_m": 0.001, "fx": -5, "fy": 40}' >bad_cam.json
check "a camera file with a negative focal length is refused naming fx" bash -c "! '$prolit' estimate cap --camera bad_cam.json --stage1 oracle --out e8 >log 2>&1 && grep -q 'bad_cam.json at /fx' log && test ! -e e8"
echo '{"prolit_camera": 1, "baseline_m": 0.001, "hfov_deg": 40, "rows": 3}' >bad_cam.json
check "a camera file whose rows disagree with the folder is refused" bash -c "! '$prolit' estimate cap --camera bad_cam.json --stage1 oracle --out e8 >log 2>&1 && grep -q '5 x 5 grid' log"
echo '{"prolit_camera": 1, "baseline_m": 1e308, "hfov_deg": 40}' >bad_cam.json
check "a camera file with a 1e308 m baseline is refused" bash -c "! '$prolit' estimate cap --camera bad_cam.json --stage1 oracle --out e8 >log 2>&1 && grep -q 'baseline' log"
ln -s /dev/zero zero_cam.json
check "a camera file that is a link to /dev/zero is refused at once" bash -c "! timeout 20 '$prolit' estimate cap --camera zero_cam.json --stage1 oracle --out e8 >log 2>&1 && grep -q 'zero_cam.json' log"
# --overwrite replaces only a folder the same command wrote, and only what it wrote; a baseline is
# read strictly (reliability round 3).
mkdir decoy && echo canary >decoy/canary.txt && echo '{"not": "prolit"}' >decoy/report.json && cp decoy/report.json decoy/estimates.json
check "eval --overwrite of a folder holding report.json {\"not\": \"prolit\"} is refused" bash -c "! '$prolit' eval --dataset ds --out decoy --overwrite ${fast[*]} >log 2>&1 && grep -q 'is not output of .prolit eval.' log"
check "estimate --overwrite of a folder holding estimates.json {\"not\": \"prolit\"} is refused" bash -c "! '$prolit' estimate ds --out decoy --overwrite ${fast[*]} >log 2>&1 && grep -q 'is not output of .prolit estimate.' log"
check "...and the decoy's canary survives" grep -qx canary decoy/canary.txt
echo canary >r2/canary.txt
check "eval --overwrite of its own report folder with a user's file in it is refused, naming the file" bash -c "! '$prolit' eval --dataset ds --out r2 --overwrite ${fast[*]} >log 2>&1 && grep -q 'canary.txt, which prolit did not write' log && test -f r2/canary.txt"
rm r2/canary.txt
check "eval --overwrite replaces its own report folder" bash -c "'$prolit' eval --dataset ds --out r2 --overwrite ${fast[*]} >log 2>&1 && python3 -c \"import json,sys;sys.exit(0 if json.load(open('r2/prolit-output.json'))['command']=='eval' else 1)\""
check "estimate --overwrite of an eval folder is refused (another command's output)" bash -c "! '$prolit' estimate ds --out r2 --overwrite ${fast[*]} >log 2>&1 && grep -q 'written by .prolit eval.' log && test -f r2/report.json"
bad_baseline() {  # bad_baseline <python edit of r> <text in the message>
  python3 - "$1" <<'PY'
import json, sys
r = json.load(open('r1/report.json'))
exec(sys.argv[1])
json.dump(r, open('bad_base.json', 'w'))
PY
  ! "$prolit" eval --dataset ds --out e_base ${fast[*]} --baseline bad_base.json >log 2>&1 && grep -q -- "$2" log && test ! -e e_base
}
check "a baseline with a negative ADD-S is refused naming the key" bad_baseline "r['instances'][0]['adds_m'] = -37.5" "bad_base.json at instances/0/adds_m"
check "a baseline AUC of 1.5 is refused" bad_baseline "r['pose']['all']['adds_auc'] = 1.5" "pose/all/adds_auc"
check "a baseline that is not an eval report is refused" bad_baseline "r['format'] = 'prolit-segmentation-report'" "not a report of .prolit eval."
check "a baseline of another test set is refused: no meaningless paired change" bad_baseline "r['instances'] = r['instances'][1:]" "cannot be compared with this run"
cp -r ds ds_empty && python3 -c "
import glob, json
for p in glob.glob('ds_empty/frames/*/frame.json'):
    j = json.load(open(p)); j['objects'] = []; json.dump(j, open(p, 'w'))"
check "eval on frames that list no objects says there is nothing to score and exits non-zero" bash -c "! '$prolit' eval --dataset ds_empty --out e_empty ${fast[*]} >log 2>&1 && grep -q 'nothing to score' log && test ! -e e_empty"
"$prolit" eval --dataset ds --out e_cap --max-detections 1 ${fast[*]} >log 2>&1
check "--max-detections is applied and recorded, with stage 2's time per light field" python3 -c "
import json, sys
r = json.load(open('e_cap/report.json'))
sys.exit(0 if r['options']['max_detections'] == 1 and r['detection']['estimates'] <= 3 and r['stage2_max_seconds_per_frame'] >= r['stage2_seconds_per_frame'] > 0 else 1)"
check "--max-detections 0 is refused" bash -c "! '$prolit' eval --dataset ds --out e_cap0 --max-detections 0 >log 2>&1 && grep -q 'max-detections' log && test ! -e e_cap0"
"$prolit" render --scenario "$src/tests/generator/data/small.json" --seed 5 --frame 0 --centre-view-only --out one_view >/dev/null 2>&1
check "PMCL on a one-view light field (no parallax, every pose would score 1) is refused" bash -c "test -f one_view/frame.json && ! '$prolit' estimate one_view --method pmcl --out e_one >log 2>&1 && grep -q 'at least two views' log && test ! -e e_one"
check "--seed -1 is refused, not wrapped to 2^64 - 1" bash -c "! '$prolit' eval --scenario '$src/tests/generator/data/small.json' --seed -1 --frames 1 --out e_seed >log 2>&1 && grep -q 'must not be negative' log && test ! -e e_seed"
[ "$fails" -eq 0 ] && echo "all eval checks passed" || echo "$fails eval checks failed"
exit "$fails"
