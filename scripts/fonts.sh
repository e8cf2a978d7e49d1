# The fonts the measurement scripts run on (sourced; name|path|face index), as Debian installs
# them (fonts-noto-cjk, fonts-lxgw-wenkai, fonts-smiley-sans,
# fonts-wqy-zenhei, fonts-arphic-ukai, fonts-cns11643-kai).
# Development fonts: every choice is made on these. (A rule on ⿺是X sources was also chosen on AR
# PL KaitiM Big5, /usr/share/fonts/truetype/arphic-bkai00mp/bkai00mp.ttf from
# fonts-arphic-bkai00mp, for its ⿺是 sources; docs/results.md says where.)
DEV_FONTS=(
  "noto-serif-sc|/usr/share/fonts/opentype/noto/NotoSerifCJK-Regular.ttc|2"
  "tw-kai|/usr/share/fonts/truetype/cns11643/TW-Kai-98_1.ttf|0"
)
# Acceptance fonts: measured once, after the choices (Noto Sans CJK SC is CAR's training font).
ACCEPTANCE_FONTS=(
  "noto-sans-sc|/usr/share/fonts/opentype/noto/NotoSansCJK-Regular.ttc|2"
  "lxgw-wenkai|/usr/share/fonts/truetype/lxgw-wenkai/LXGWWenKai-Regular.ttf|0"
  "smiley-sans|/usr/share/fonts/truetype/smiley-sans/SmileySans-Oblique.ttf|0"
  "wqy-zenhei|/usr/share/fonts/truetype/wqy/wqy-zenhei.ttc|0"
  "arphic-ukai|/usr/share/fonts/truetype/arphic/ukai.ttc|0"
)
