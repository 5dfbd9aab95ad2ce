# expect-key: 
# expect-text: not valid YAML
campaign: [smoke
rule: exact
