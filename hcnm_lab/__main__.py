from hcnm_lab.core.startup import loading

with loading(freeze=True):  # the imports, without the collector (hcnm_lab/core/startup.py)
    from hcnm_lab.app import main

main()
