from hcnm_lab.startup import loading

with loading(freeze=True):  # the imports, without the collector (hcnm_lab/startup.py)
    from hcnm_lab.app import main

main()
